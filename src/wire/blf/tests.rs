use super::*;

fn frames(n: u64, t0: u64) -> Vec<LogFrame> {
    (0..n)
        .map(|i| LogFrame {
            time_us: Some(t0 + i * 1_003 + i % 7),
            iface: "can0".into(),
            id: if i % 5 == 0 {
                0x1ABC_DEF0
            } else {
                0x7C0 + (i % 40) as u32
            },
            extended: i % 5 == 0,
            // Every sixth an FD frame, as the node's authenticated messages are.
            fd: i % 6 == 1,
            data: if i % 6 == 1 {
                (0..16).collect()
            } else {
                (0..(i % 9) as u8).collect()
            },
        })
        .collect()
}

fn encode(fs: &[LogFrame]) -> Vec<u8> {
    let mut e = Encoder::new();
    let mut body = Vec::new();
    for f in fs {
        e.push(f, &mut body);
    }
    let header = e.finish(&mut body);
    let mut file = header.to_vec();
    file.extend_from_slice(&body);
    assert_eq!(
        u64_at(&file, 16),
        Some(file.len() as u64),
        "file size in the header"
    );
    file
}

fn decode(file: &[u8], chunk: usize) -> Result<Vec<LogFrame>, BlfError> {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    for c in file.chunks(chunk) {
        d.feed(c);
        while let Some(f) = d.next_frame()? {
            out.push(f);
        }
    }
    d.finish()?;
    Ok(out)
}

#[test]
fn round_trip_from_zero_and_from_a_unix_time() {
    for t0 in [0, 1_797_345_000_123_457] {
        // 6 000 frames: three containers, objects split across them.
        let fs = frames(6_000, t0);
        let file = encode(&fs);
        assert_eq!(decode(&file, 1 << 16).unwrap(), fs);
        assert_eq!(decode(&file, 777).unwrap(), fs);
    }
    // Every padding length, fed in chunks that end inside the padding.
    for n in 1..9 {
        let small = frames(n, 1_797_345_000_123_457);
        for chunk in 1..6 {
            assert_eq!(decode(&encode(&small), chunk).unwrap(), small, "{n} frames");
        }
    }
    assert!(decode(&encode(&[]), 5).unwrap().is_empty());
}

#[test]
fn bad_files_are_named() {
    assert_eq!(decode(b"", 4), Err(BlfError::NotBlf));
    assert_eq!(decode(b"PK\x03\x04 not a blf", 4), Err(BlfError::NotBlf));
    let file = encode(&frames(100, 0));
    let cut = &file[..file.len() - 10];
    assert!(matches!(decode(cut, 64), Err(BlfError::Truncated(_))));
    let mut bad = file.clone();
    bad[HEADER_SIZE] = b'X';
    assert!(matches!(decode(&bad, 64), Err(BlfError::Bad { .. })));
    let mut garbage = file[..HEADER_SIZE + 32].to_vec();
    garbage.extend_from_slice(&[0x55; 200]);
    assert!(decode(&garbage, 64).is_err());
}
