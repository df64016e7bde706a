use super::*;
use crate::node::canopen::cob;

fn operational_tcu() -> Slave {
    let od = Common::of(RoleId::Tcu(2), 100, 1).unwrap();
    Slave::new(RoleId::Tcu(2), od, Startup::SelfStart, 10_000, 4)
}

fn nmt(s: &mut Slave, cmd: Command, at: u64) {
    let f = Frame::from_parts(cob::NMT, &cmd.bytes(0)).unwrap();
    s.on_frame(&f, Tick(at));
}

#[test]
fn a_stop_waits_for_a_standstill_heard_lately_and_a_stopped_node_may_reset() {
    let mut s = operational_tcu();
    nmt(&mut s, Command::Stop, 1);
    assert_eq!(
        (s.state(), s.refused),
        (State::Operational, 1),
        "moving until heard"
    );
    s.heard_motion(Tick(10), false);
    nmt(&mut s, Command::Stop, 20);
    assert_eq!(
        (s.state(), s.refused),
        (State::Operational, 2),
        "standstill gone stale"
    );
    nmt(&mut s, Command::Stop, 12);
    assert_eq!(s.state(), State::Stopped, "standstill heard 2 ticks ago");
    nmt(&mut s, Command::ResetCommunication, 100);
    assert_eq!(
        s.state(),
        State::Operational,
        "a stopped node resets, and starts itself"
    );
    let malformed = Frame::from_parts(cob::NMT, &[2, 0, 0]).unwrap();
    s.on_frame(&malformed, Tick(101));
    assert_eq!(s.refused, 2, "a malformed command is no refused one");
}

#[test]
fn a_reset_restores_the_heartbeat_time_and_the_heartbeats_keep_their_dbc_phase() {
    let mut s = operational_tcu();
    nmt(&mut s, Command::EnterPreOperational, 1);
    assert_eq!(s.state(), State::Operational, "refused: moving");
    s.heard_motion(Tick(1), false);
    nmt(&mut s, Command::EnterPreOperational, 2);
    assert_eq!(s.state(), State::PreOperational);
    let write = [0x2B, 0x17, 0x10, 0, 50, 0, 0, 0];
    let req = Frame::from_parts(cob::sdo_rx(s.node()), &write).unwrap();
    s.on_frame(&req, Tick(3));
    assert_eq!(s.od.heartbeat_ms, 50);
    nmt(&mut s, Command::ResetNode, 4);
    assert_eq!(s.od.heartbeat_ms, 100, "its power-on value");
    let phase = |node| heartbeat_cadence(100, 10_000, node).unwrap().1;
    assert_ne!(
        phase(33),
        phase(34),
        "the heartbeats spread over their cycle"
    );
}

#[test]
fn the_sdo_server_answers_the_pdo_objects_and_the_live_values_of_what_it_took() {
    use crate::wire::{MessageDef, sig};
    let mut s = operational_tcu();
    let ubc = MessageDef::by_id(sig::unit_brake_command::IDS[0]).unwrap();
    let ebf = MessageDef::by_id(sig::electric_brake_feedback::IDS[1]).unwrap();
    s.serve_pdos(vec![ebf], &[(ubc, 3)], false);
    let upload = |s: &mut Slave, index: u16, sub: u8, at: u64| {
        let [lo, hi] = index.to_le_bytes();
        let req = [0x40, lo, hi, sub, 0, 0, 0, 0];
        s.on_frame(&Frame::from_parts(cob::sdo_rx(33), &req).unwrap(), Tick(at));
        let mut out = Vec::new();
        s.tick(Tick(at), Passed { ticks: 1, dead: 0 }, &mut |f| out.push(f));
        let resp = out.iter().find(|f| f.id == cob::sdo_tx(33)).unwrap();
        <[u8; 8]>::try_from(resp.payload()).unwrap()
    };
    let cob_id = upload(&mut s, 0x1400, 1, 1);
    assert_eq!(cob_id[4..], (ubc.id | 1 << 30).to_le_bytes());
    let first = upload(&mut s, 0x1600, 1, 2);
    assert_eq!(first[4..], [8, 1, 0x00, 0x21], "0x2100.1, 8 bits");
    assert_eq!(
        upload(&mut s, 0x1800, 1, 3)[4..],
        (ebf.id | 1 << 30).to_le_bytes()
    );
    let none = upload(&mut s, 0x2100, 1, 4);
    assert_eq!(none[0], 0x80, "no data before the first frame");
    let mut v = [0.0; 8];
    v[0] = 12.3;
    let f = crate::wire::frame::build(ubc, &v, &mut Default::default());
    s.live_mut().heard(&f);
    let crc = upload(&mut s, 0x2100, 1, 5);
    assert_eq!((crc[0], crc[4]), (0x4F, f.payload()[0]), "E2E_CRC, 1 byte");
}
