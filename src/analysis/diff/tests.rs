use super::*;
use crate::wire::frame::{TxCounters, build};

fn car(values: [f64; 5]) -> Frame {
    let m = MessageDef::by_name("CarBrakeStatus_01").unwrap();
    build(m, &values, &mut TxCounters::default())
}

fn brake(level: f64, tx: &mut TxCounters) -> Frame {
    let m = MessageDef::by_name("BrakeCommand").unwrap();
    build(m, &[0.0, 0.0, level, 0.0, 0.0], tx)
}

fn opts() -> DiffOptions {
    DiffOptions {
        tolerances: Vec::new(),
        time_tolerance_us: 5_000,
        from_us: 0,
        to_us: u64::MAX,
    }
}

fn capture(pressure_at: impl Fn(u64) -> f64) -> Vec<Sample> {
    (0..100u64)
        .map(|k| (k * 10_000, car([1.0, 2.0, pressure_at(k), 1.0, 0.0])))
        .collect()
}

#[test]
fn identical_captures_are_within_tolerance() {
    let a = capture(|k| k as f64);
    let r = compare(&a, &a, &opts());
    assert!(r.within_tolerance(), "{r:?}");
    assert_eq!((r.frames_a, r.frames_b, r.signals_compared), (100, 100, 5));
}

#[test]
fn a_moved_signal_is_named_with_its_first_divergence_and_its_largest() {
    let a = capture(|k| k as f64);
    let b = capture(|k| {
        if k >= 40 {
            k as f64 + (k - 40) as f64
        } else {
            k as f64
        }
    });
    let r = compare(&a, &b, &opts());
    assert_eq!(r.signals.len(), 1, "{r:?}");
    let d = &r.signals[0];
    assert_eq!(d.signal, "CarBrakeStatus_01.CylinderPressure");
    assert_eq!(d.first, Some((0.41, 41.0, 42.0)));
    assert_eq!(
        (d.max_diff, d.max_at_s, d.out_of_tolerance),
        (59.0, 0.99, 59)
    );
    let mut o = opts();
    o.tolerances = vec![("CarBrakeStatus.CylinderPressure".into(), 60.0)];
    assert!(compare(&a, &b, &o).within_tolerance());
    o.tolerances = vec![("CylinderPressure".into(), 10.0)];
    assert_eq!(
        compare(&a, &b, &o).signals[0].first.map(|f| f.0),
        Some(0.51)
    );
    o.from_us = 0;
    o.to_us = 400_000;
    o.tolerances.clear();
    assert!(
        compare(&a, &b, &o).within_tolerance(),
        "the window ends before the change"
    );
}

#[test]
fn counters_and_crcs_are_not_compared_and_missing_frames_are_counted() {
    let (mut ta, mut tb) = (TxCounters::default(), TxCounters::default());
    // B's counter starts elsewhere: every CRC and counter differs, no signal does.
    let _ = brake(0.0, &mut tb);
    let a: Vec<Sample> = (0..50).map(|k| (k * 10_000, brake(7.0, &mut ta))).collect();
    let b: Vec<Sample> = (0..50)
        .map(|k| (k * 10_000 + 300, brake(7.0, &mut tb)))
        .collect();
    assert!(compare(&a, &b, &opts()).within_tolerance());
    let r = compare(&a, &b[..30], &opts());
    assert_eq!(r.unpaired.len(), 1);
    let u = &r.unpaired[0];
    assert_eq!(
        (u.message.as_str(), u.only_in_a, u.only_in_b, u.first_s),
        ("BrakeCommand", 20, 0, 0.3)
    );
    let mut o = opts();
    o.time_tolerance_us = 100;
    let r = compare(&a, &b, &o);
    assert_eq!((r.unpaired[0].only_in_a, r.unpaired[0].only_in_b), (50, 50));
}
