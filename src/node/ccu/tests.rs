use super::*;
use crate::node::lockstep::fixtures::{bus, config, last};
use crate::node::plan::RoleSet;
use crate::node::scenario::Scenario;
use sig::brake_command as bc;

fn desk_and_ccu(level: BrakeLevel) -> crate::node::lockstep::Lockstep {
    let roles = RoleSet {
        driver: true,
        ccu: true,
        ..RoleSet::NONE
    };
    bus(&config(), roles, Scenario::constant(level, 600.0))
}

#[test]
fn the_handle_becomes_the_train_command_and_eb_latches() {
    // The guards take a first frame with its successor: the desk's second, at tick 3.
    let mut b = desk_and_ccu(BrakeLevel::Service(5));
    b.run(5);
    let v = last(&b, bc::FIRST_ID).unwrap();
    assert_eq!(v[bc::LEVEL], frame::level_code(BrakeLevel::Service(5)));
    assert_eq!(v[bc::EB_LATCHED], bc::EbLatched::No.phys());
    let mut b = desk_and_ccu(BrakeLevel::Emergency);
    b.run(5);
    let v = last(&b, bc::FIRST_ID).unwrap();
    assert_eq!(v[bc::LEVEL], frame::level_code(BrakeLevel::Emergency));
    assert_eq!(v[bc::EB_LATCHED], bc::EbLatched::Yes.phys());
    assert_eq!(v[bc::MODE], bc::Mode::Emergency.phys());
    let why = b.roles[1].events().iter().find_map(|e| match e.cause {
        Cause::EbLatched { why } => Some(why),
        _ => None,
    });
    assert_eq!(why, Some(Latch::Handle));
}

#[test]
fn a_silent_desk_latches_eb_after_its_timeout_of_its_own_cycles() {
    let mut b = desk_and_ccu(BrakeLevel::Service(3));
    let mut last_delivered = 0;
    for _ in 0..100 {
        b.step();
        if last(&b, sig::driver_command_auth::FIRST_ID).is_some() {
            last_delivered = b.tick().0;
        }
    }
    // From now on the desk's (role 0) frames no longer reach the CCU; the ones it sent at
    // the last tick are the first to go.
    if last(&b, sig::driver_command_auth::FIRST_ID).is_some() {
        last_delivered = b.tick().0 - 2;
    }
    let mut latched_at = None;
    for _ in 0..20 {
        b.step_with(|_, s| s.from != Some(0));
        let v = last(&b, bc::FIRST_ID).unwrap();
        if latched_at.is_none() && v[bc::EB_LATCHED] == bc::EbLatched::Yes.phys() {
            latched_at = Some(b.tick().0);
        }
    }
    // Lost once silent for more than 3 of the desk's 20 ms cycles (6 ticks) after its last
    // frame was sent: at the 7th tick.
    let after = latched_at.expect("EB latched") - last_delivered;
    assert_eq!(
        after, 7,
        "latched {after} ticks after the last DriverCommand"
    );
    let causes: Vec<Cause> = b.roles[1]
        .events()
        .iter()
        .map(|e| e.cause.clone())
        .collect();
    assert!(causes.contains(&Cause::DriverLost), "{causes:?}");
    assert!(
        causes.contains(&Cause::EbLatched {
            why: Latch::DriverLost
        }),
        "{causes:?}"
    );
}

#[test]
fn missing_heartbeats_degrade_the_command_after_the_grace() {
    let mut b = desk_and_ccu(BrakeLevel::Release);
    b.run(40);
    assert_eq!(
        last(&b, bc::FIRST_ID).unwrap()[bc::MODE],
        bc::Mode::Normal.phys()
    );
    b.run(20);
    // No vehicle, EBCU or TCU on this bus: after the 0.5 s grace every one is missing.
    assert_eq!(
        last(&b, bc::FIRST_ID).unwrap()[bc::MODE],
        bc::Mode::Degraded.phys()
    );
    let missing = b.roles[1]
        .events()
        .iter()
        .filter(|e| matches!(e.cause, Cause::NodeMissing { missing: true, .. }))
        .count();
    assert_eq!(missing, 1 + 2 + 3, "the vehicle, 2 EBCUs and 3 TCUs");
}
