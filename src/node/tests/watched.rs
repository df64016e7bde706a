//! Unit tests of a watched source: signs of life are not data.

use super::*;
use crate::node::lockstep::fixtures::config;
use crate::wire::e2e::protect;
use crate::wire::frame::Frame;

fn ubc() -> &'static MessageDef {
    MessageDef::by_name("UnitBrakeCommand_02").expect("in the DBC")
}

/// A UnitBrakeCommand with every car's pressure at `kpa`.
fn command(counter: u8, kpa: f64) -> Frame {
    let m = ubc();
    let mut p = [0u8; 8];
    crate::wire::codec::encode(m, &[0.0, 0.0, kpa, kpa, kpa, kpa, kpa], &mut p).unwrap();
    protect(m.e2e_data_id.unwrap(), counter, &mut p);
    Frame::from_parts(m.id, &p).unwrap()
}

/// A recording of another run replayed a tick ahead of the sender: byte for byte the sender's
/// frames for `same` ticks, then the other run's pressures, each tick's two frames in the
/// order `order` draws. Gives, for each tick, the link and the tick of the last frame
/// delivered.
fn replay(same: u64, order: &[bool]) -> Vec<(Link, Option<Tick>)> {
    let cfg = config();
    let mut w = Watched::new(ubc(), &cfg);
    let mut live = Liveness::new(64);
    let tick_us = cfg.tick_us();
    let mut fed = None;
    let mut out = Vec::new();
    for (t, &recording_first) in (1u64..).zip(order) {
        let genuine = |k: u64| command((k % 15) as u8, 20.0 + k as f64);
        let recorded = |k: u64| {
            if k < same {
                genuine(k)
            } else {
                command((k % 15) as u8, 300.0 - k as f64)
            }
        };
        let mut frames = [(genuine(t), false), (recorded(t + 1), true)];
        if recording_first {
            frames.reverse();
        }
        let k = Tick(t);
        for (f, forged) in frames {
            live.saw(k);
            let rx = Received {
                forged,
                ..Received::at_tick(k, k, f, tick_us)
            };
            if let Some(d) = w.accept(&rx) {
                fed = Some(d.at);
            }
        }
        live.tick(k);
        while let Some(d) = w.settle() {
            fed = Some(d.at);
        }
        out.push((w.judge(&live), fed));
    }
    out
}

proptest::proptest! {
    /// Whatever the order of a tick's two frames, a source whose values have not reached the
    /// role for longer than its timeout (and the cycle a contested ID delivers late) is lost:
    /// a replayed stream that keeps the line busy must not hold a role on its last values.
    #[test]
    fn a_source_that_delivers_nothing_is_lost_whatever_keeps_its_line_busy(
        same in 0u64..40,
        order in proptest::collection::vec(proptest::bool::ANY, 200),
    ) {
        let timeout = u64::from(config().timeout_ticks);
        for (t, (link, fed)) in (1u64..).zip(replay(same, &order)) {
            if link == Link::Fresh {
                // Before any delivery, since the first frame (tick 1).
                let age = t - fed.map_or(1, |f| f.0);
                proptest::prop_assert!(age <= timeout + 1, "tick {t}: fresh, fed {age} ticks ago");
            }
        }
    }
}

/// The sender alone: every frame is delivered in its tick, and the link stays fresh.
#[test]
fn a_clean_stream_is_fresh_from_its_second_frame_on() {
    let cfg = config();
    let mut w = Watched::new(ubc(), &cfg);
    let mut live = Liveness::new(64);
    for t in 1..100u64 {
        let k = Tick(t);
        live.saw(k);
        let rx = Received::at_tick(k, k, command((t % 15) as u8, 50.0), cfg.tick_us());
        let now = w.accept(&rx);
        live.tick(k);
        let settled = w.settle();
        assert!(
            t == 1 || now.or(settled).is_some(),
            "tick {t}: nothing delivered"
        );
        assert_eq!(w.judge(&live), Link::Fresh, "tick {t}");
    }
}
