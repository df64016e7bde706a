//! Unit tests of the ASC reader and writer.

use super::*;

fn frame(t: u64, id: u32, ext: bool, data: &[u8]) -> LogFrame {
    LogFrame {
        time_us: Some(t),
        iface: "can0".into(),
        id,
        extended: ext,
        fd: data.len() > 8,
        data: data.to_vec(),
    }
}

#[test]
fn round_trip_keeps_every_microsecond() {
    let frames = [
        frame(1_765_765_800_123_457, 0x80, false, &[0x12, 0x34, 0x56]),
        frame(1_765_765_800_133_458, 0x1ABCDEF, true, &[]),
        frame(
            1_765_765_860_000_001,
            0x7FF,
            false,
            &[1, 2, 3, 4, 5, 6, 7, 8],
        ),
    ];
    let mut s = String::new();
    let start = write_header(&mut s, 1_765_765_800_123_457);
    assert_eq!(start, 1_765_765_800_123_000);
    for f in &frames {
        write_line(&mut s, start, f);
    }
    write_footer(&mut s);
    assert!(s.contains("date Mon Dec 15 02:30:00.123 am 2025"), "{s}");
    assert!(
        s.contains("   0.000457 1  80              Rx   d 3 12 34 56\n"),
        "{s}"
    );
    let mut r = Reader::new();
    let back: Vec<LogFrame> = s.lines().filter_map(|l| r.line(l).unwrap()).collect();
    assert_eq!(back, frames);
    assert_eq!(r.skipped, 0);
}

#[test]
fn canoe_lines_errors_and_deltas() {
    let mut r = Reader::new();
    for l in [
        "date Tue Dec 15 02:30:00.000 pm 2026",
        "base dec  timestamps relative",
        "   1.500000 1  128             Rx   d 2 1 255  Length = 0 BitCount = 0",
        "   0.250000 2  ErrorFrame",
    ] {
        let _ = r.line(l).unwrap();
    }
    assert_eq!(r.skipped, 0, "an ErrorFrame is a frame");
    let f = r
        .line("   0.250000 1  256x            Tx   d 1 7")
        .unwrap()
        .unwrap();
    assert_eq!((f.id, f.extended, f.data.clone()), (256, true, vec![7]));
    // 2026-12-15 14:30 UTC, then 1.5 + 0.25 + 0.25 s of deltas.
    assert_eq!(f.time_us, Some(1_797_345_000_000_000 + 2_000_000));
    for bad in [
        "   0.1 1  80 Rx d 9 1",
        "   0.1 1  80 Rx d 3 1 2",
        "   0.1 1  800 Rx d 0",
    ] {
        let mut r = Reader::new();
        assert!(r.line(bad).is_err(), "{bad}");
    }
}
