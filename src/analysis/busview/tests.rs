use super::*;
use crate::wire::frame::{TxCounters, build};

fn send(v: &mut BusView, t: f64, name: &str, values: &[f64], tx: &mut TxCounters) {
    let m = MessageDef::by_name(name).unwrap();
    let f = build(m, values, tx);
    v.on_frame(t, f.id, false, f.payload());
}

#[test]
fn the_train_comes_from_the_frames_and_forged_frames_do_not_enter() {
    let mut v = BusView::new(None);
    let mut tx = TxCounters::default();
    for k in 0..50 {
        let t = 100.0 + k as f64 * 0.01;
        send(
            &mut v,
            t,
            "CarBrakeStatus_01",
            &[0.0, 10.0, 120.0, 1.0, 0.0],
            &mut tx,
        );
        send(
            &mut v,
            t,
            "CarBrakeStatus_02",
            &[50.0, 0.0, 29.0, 1.0, 0.0],
            &mut tx,
        );
        send(
            &mut v,
            t,
            "ElectricBrakeFeedback_02",
            &[0.0, 0.0, 50.0, 100.0, 0.0],
            &mut tx,
        );
        send(
            &mut v,
            t,
            "BrakeCommand",
            &[0.0, 0.0, 7.0, 0.0, 0.0],
            &mut tx,
        );
        send(
            &mut v,
            t,
            "VehicleMotion",
            &[0.0, 0.0, 100.0 - k as f64, k as f64, 1.0, 0.0],
            &mut tx,
        );
    }
    assert_eq!(v.consist().as_deref(), Some("TM"));
    assert_eq!(v.command.level, Some("7N"));
    assert!((v.now - 0.49).abs() < 1e-9);
    assert_eq!(
        v.rows.len(),
        49,
        "a row a VehicleMotion after the application"
    );
    // A frame with a broken CRC is counted and not believed.
    let m = MessageDef::by_name("BrakeCommand").unwrap();
    let mut f = build(m, &[0.0, 0.0, 0.0, 0.0, 0.0], &mut tx);
    f.data[0] ^= 0xFF;
    v.on_frame(100.5, f.id, false, f.payload());
    assert_eq!(v.command.level, Some("7N"));
    assert_eq!(v.e2e["BrakeCommand"].crc_or_data_id, 1);
    // Garbage of every kind is counted, never a panic.
    v.on_frame(100.6, 0x7FF, false, &[1, 2, 3]);
    v.on_frame(100.6, 0x2000_0040, true, &[0; 8]);
    v.on_frame(100.6, 0x1234_5678, true, &[0; 8]);
    v.on_frame(99.0, sig::brake_command::FIRST_ID, false, &[]);
    assert_eq!((v.error_frames, v.bus_off), (1, 1));
    assert!(v.summary().contains("train: TM (2 cars in 1 units)"));
}
