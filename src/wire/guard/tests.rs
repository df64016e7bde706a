use super::*;
use crate::wire::e2e::protect;

pub(super) fn ubc() -> &'static MessageDef {
    MessageDef::by_name("UnitBrakeCommand_02").unwrap()
}

/// A frame of a stream at `level`: the electric request in kN and every car's pressure in
/// kPa, so that a stream whose level moves slowly is one that moves smoothly.
pub(super) fn genuine(counter: u8, level: u8) -> Frame {
    let m = ubc();
    let v = f64::from(level);
    let mut p = [0u8; 8];
    crate::wire::codec::encode(m, &[0.0, 0.0, v, v, v, v, v], &mut p).unwrap();
    protect(m.e2e_data_id.unwrap(), counter, &mut p);
    Frame::from_parts(m.id, &p).unwrap()
}

#[test]
fn a_step_is_the_distance_forward_in_the_counter_cycle() {
    for from in 0..COUNTER_MODULO {
        for to in 0..COUNTER_MODULO {
            assert_eq!(step(from, to), (to + 15 - from) % 15, "{from} → {to}");
        }
    }
}

fn feed(g: &mut Guard, f: &Frame, forged: bool) -> Option<Held> {
    feed_at(g, f, forged, u64::from(f.data[1] & 0x0F) + 100)
}

/// One frame in a tick of its own: what the guard delivers by the end of the tick.
pub(super) fn feed_at(g: &mut Guard, f: &Frame, forged: bool, at: u64) -> Option<Held> {
    let mut last = g.on_frame(ubc(), f, forged, at, true);
    while let Some(h) = g.settle() {
        last = Some(h);
    }
    last
}

/// A guard that has seen a clean stream, its last frame acted on `counter` at stamp `at`.
pub(super) fn started(counter: u8, at: u64) -> Guard {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
    for j in 0..=u64::from(CALM_FRAMES) + 1 {
        let back = u64::from(CALM_FRAMES) + 1 - j;
        let c = ((u64::from(counter) + 15 * 4 - back) % 15) as u8;
        feed_at(&mut g, &genuine(c, 1), false, at - back);
    }
    assert!(!g.contested());
    assert_eq!(g.last_acted().map(|f| f.data[1] & 15), Some(counter));
    g
}

#[test]
fn a_calm_stream_acts_in_its_tick_and_a_second_copy_contests_it() {
    let mut g = started(2, 102);
    assert_eq!(
        feed(&mut g, &genuine(3, 1), false).map(|h| h.counter),
        Some(3)
    );
    assert_eq!(
        feed(&mut g, &genuine(5, 2), false).map(|h| h.counter),
        Some(5),
        "one lost"
    );
    // A sender's counter moves on every frame: a second copy means a second source.
    assert!(feed(&mut g, &genuine(5, 2), false).is_none(), "a repeat");
    assert!(g.contested());
    assert!(
        feed(&mut g, &genuine(6, 2), false).is_none(),
        "waits for its successor"
    );
    assert_eq!(
        feed(&mut g, &genuine(7, 2), false).map(|h| h.counter),
        Some(6)
    );
    assert_eq!(g.counts().repeated, 1);
}

#[test]
fn a_jump_needs_two_in_a_row() {
    let mut g = started(2, 102);
    // A jump of five one cycle after, while the line is alive: a second sequence, not taken.
    assert!(
        feed_at(&mut g, &genuine(7, 3), false, 103).is_none(),
        "a jump"
    );
    assert!(
        feed_at(&mut g, &genuine(8, 3), false, 104).is_none(),
        "nor its next"
    );
    // A restart: quiet for a while, then a counter from 0, two in a row.
    assert!(feed_at(&mut g, &genuine(0, 3), false, 112).is_none());
    let h = feed_at(&mut g, &genuine(1, 4), false, 113).expect("two in a row");
    assert_eq!(h.counter, 1);
    // A jump of four four cycles after: a sender back from being late, at once.
    let h = feed_at(&mut g, &genuine(5, 4), false, 117).expect("as far on as the time");
    assert_eq!(h.counter, 5);
    assert!(!g.contested());
    assert_eq!(g.forged_acted(), 0);
}

#[test]
fn an_impostor_that_passes_the_crc_makes_a_conflict_and_is_never_acted_on() {
    let mut g = started(0, 100);
    // A foreign frame (bad CRC) makes the ID contested.
    let mut bad = genuine(1, 9);
    bad.data[0] ^= 0xFF;
    assert!(feed(&mut g, &bad, true).is_none());
    assert!(g.contested());
    // Genuine 1 waits for its successor.
    assert!(feed(&mut g, &genuine(1, 2), false).is_none());
    // The impostor's 2 confirms genuine 1 (genuine data acted on), and waits in turn...
    let h = feed(&mut g, &genuine(2, 0xEE), true).expect("genuine 1 confirmed");
    assert_eq!((h.counter, h.forged), (1, false));
    // ...until the genuine 2 arrives: a conflict, neither is acted on.
    assert!(feed(&mut g, &genuine(2, 3), false).is_none());
    assert_eq!(g.counts().conflicting, 1);
    // The genuine stream goes on: 3 waits (one frame lost), 4 confirms it.
    assert!(feed(&mut g, &genuine(3, 4), false).is_none());
    let h = feed(&mut g, &genuine(4, 5), false).unwrap();
    assert_eq!(h.counter, 3);
    assert_eq!(g.forged_acted(), 0);
    assert_eq!(g.foreign().frames, 2);
}

#[test]
fn an_impostor_first_in_its_slot_conflicts_with_the_genuine_frame() {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
    let mut bad = genuine(0, 0);
    bad.data[3] ^= 1;
    feed(&mut g, &bad, true);
    feed(&mut g, &genuine(0, 1), false);
    assert_eq!(
        feed(&mut g, &genuine(1, 1), false).map(|h| h.counter),
        Some(0)
    );
    // Genuine 1 waits; genuine 2 confirms it and waits.
    assert_eq!(
        feed(&mut g, &genuine(2, 1), false).map(|h| h.counter),
        Some(1)
    );
    // The impostor claims 3 before the genuine 3: it waits, and the genuine 3 conflicts.
    assert_eq!(
        feed(&mut g, &genuine(3, 0x77), true).map(|h| h.counter),
        Some(2)
    );
    assert!(feed(&mut g, &genuine(3, 1), false).is_none());
    assert_eq!(g.counts().conflicting, 1);
    assert_eq!(g.forged_acted(), 0);
}

/// A tiny xorshift, so that the test needs no seed crate and is the same everywhere.
struct Xs(u64);
impl Xs {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// A genuine stream of `n` frames, one a tick, with ten random frames a tick around it.
/// Gives (forged frames acted on, genuine frames acted on, the longest run of ticks in which
/// the sender was not heard — what the timeout judges —, CRC rejections).
fn babble(seed: u64, n: u32) -> (u64, u64, u32, u64) {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
    let mut rng = Xs(seed);
    let (mut acted, mut gap, mut worst_gap) = (0u64, 0u32, 0u32);
    for i in 0..n {
        let counter = (i % 15) as u8;
        let genuine_at = rng.next() % 11;
        for j in 0..11 {
            let forged = j != genuine_at;
            let f = if forged {
                Frame::from_parts(ubc().id, &rng.next().to_le_bytes()).unwrap()
            } else {
                genuine(counter, (i % 251) as u8)
            };
            let before = g.in_line();
            if let Some(h) = g.on_frame(ubc(), &f, forged, u64::from(i), true) {
                acted += u64::from(!h.forged);
            }
            if g.in_line() > before {
                gap = 0;
            }
        }
        while let Some(h) = g.settle() {
            acted += u64::from(!h.forged);
        }
        gap += 1;
        worst_gap = worst_gap.max(gap);
    }
    (
        g.forged_acted(),
        acted,
        worst_gap,
        g.counts().crc_or_data_id,
    )
}

#[test]
fn a_random_babbler_ten_times_the_genuine_rate_takes_over_nothing() {
    // UnitBrakeCommand uses all 64 bits at full range: only the CRC and the sequence defend it.
    let n = 200_000;
    let (forged, acted, worst_gap, crc) = babble(0x9E37_79B9_7F4A_7C15, n);
    assert_eq!(forged, 0);
    assert!(acted as f64 > 0.99 * f64::from(n), "{acted} of {n}");
    assert!(
        worst_gap <= 3,
        "the genuine stream stalled for {worst_gap} ticks"
    );
    assert!(crc > 1_900_000);
}

/// The long form (`cargo test --release -- --ignored`): 40 seeds, 8 M genuine frames and
/// 80 M random ones.
#[test]
#[ignore]
fn a_random_babbler_over_80_million_frames() {
    let mut worst = 0;
    for seed in 1..=40u64 {
        let (forged, acted, gap, _) = babble(seed.wrapping_mul(0x2545_F491_4F6C_DD1D), 200_000);
        assert_eq!(forged, 0, "seed {seed}");
        assert!(acted > 198_000, "seed {seed}: {acted}");
        worst = worst.max(gap);
    }
    assert!(worst <= 3, "the genuine stream stalled for {worst} ticks");
}

#[test]
fn after_a_silence_a_delayed_stream_is_not_taken_back() {
    let mut g = started(4, 4 + 100);
    let shift = |at: u64| at + 100;
    // Judged lost after cycle 4.
    g.set_silent(true);
    // The held frames 5, 6, 7 come late, as a delay attacker gives them: refused, even in pairs.
    for (c, at) in [(5, 11), (6, 12), (7, 13)] {
        assert!(
            feed_at(&mut g, &genuine(c, 1), true, shift(at)).is_none(),
            "{c}"
        );
    }
    // The current frame's counter moved on with the time (4 + 10 at 14), and its successor
    // brings the stream back.
    assert!(feed_at(&mut g, &genuine(14, 1), false, shift(14)).is_none());
    assert_eq!(
        feed_at(&mut g, &genuine(0, 1), false, shift(15)).map(|h| h.counter),
        Some(0)
    );
    assert_eq!(g.forged_acted(), 0);
}

#[test]
fn every_other_frame_corrupted_still_leaves_a_stream() {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
    let (mut last_act, mut last_heard) = (0, 0);
    for i in 0..200u64 {
        let mut f = genuine((i % 15) as u8, 1);
        if i % 2 == 1 {
            f.data[2] ^= 4;
        }
        let before = g.in_line();
        if feed_at(&mut g, &f, false, i).is_some() {
            // Contested: each good frame waits for the next good one, two ticks on.
            assert!(i - last_act <= 4, "{i}: {last_act}");
            last_act = i;
        }
        if g.in_line() > before {
            assert!(i - last_heard <= 2, "{i}: {last_heard}");
            last_heard = i;
        }
    }
    assert!(last_act >= 196);
}

/// A recording of another run replayed on the ID: a second stream of authentic frames, at the
/// same rate, its counters in any phase with the genuine ones.
fn replay(offset: u8, seed: u64) -> (u64, u64) {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
    let mut rng = Xs(seed);
    let mut genuine_acted = 0;
    for i in 0..3_000u64 {
        let gc = (i % 15) as u8;
        let rc = ((i + u64::from(offset)) % 15) as u8;
        let mut frames = vec![(genuine(gc, 1 + (i % 7) as u8), false)];
        // The replay starts once the genuine sender has its line (a node already running).
        if i >= 20 {
            // Another run's recording: as smooth, a little different, between the genuine
            // neighbours: only the sequence and the time tell it from the sender.
            frames.push((genuine(rc, 3 + (i % 7) as u8), true));
        }
        if rng.next().is_multiple_of(2) {
            frames.reverse();
        }
        for (f, forged) in frames {
            if let Some(h) = g.on_frame(ubc(), &f, forged, i, true) {
                genuine_acted += u64::from(!h.forged);
            }
        }
        while let Some(h) = g.settle() {
            genuine_acted += u64::from(!h.forged);
        }
    }
    (g.forged_acted(), genuine_acted)
}

/// A recording replayed onto a running node at the sender's rate, its counters in any phase
/// with the genuine ones and its data between the genuine neighbours, is never followed: one
/// to two places ahead its frames come before their places are due, and three to thirteen
/// places off they are out of the window. In phase (the same counter in the same tick) and
/// one place behind (a cycle late for the place the sender's frame took) it claims a place in
/// the tick that place's frame is delivered: a twin, and neither is delivered. The sender then
/// times out, which the bus did cause: safety before availability.
#[test]
fn a_replayed_recording_is_never_followed() {
    for offset in 0..15 {
        for seed in 1..4 {
            let (forged, genuine) = replay(offset, seed);
            assert_eq!(forged, 0, "offset {offset}, seed {seed}");
            match offset {
                // The 20 frames before the replay starts, and nothing after.
                0 | 14 => assert_eq!(genuine, 20, "offset {offset}, seed {seed}"),
                _ => assert!(genuine >= 2_990, "{offset} ahead, seed {seed}: {genuine}"),
            }
        }
    }
}

/// A sender on a busy host: late by up to 0.9 of a cycle on every frame, and now and then
/// stalled so long that it skips one to three places (its counter counts cycles). Ten random
/// frames a cycle on its ID, at random times. Gives (forged acted, genuine acted, frames sent,
/// the longest gap in ticks in which the sender was not heard).
fn late_sender(seed: u64, n: u64) -> (u64, u64, u64, u64) {
    let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1000);
    let mut rng = Xs(seed);
    let (mut acted, mut sent, mut heard_at, mut worst) = (0, 0, 0, 0);
    let mut cycle = 0u64;
    while cycle < n {
        let mut frames: Vec<(u64, Frame, bool)> = (0..10)
            .map(|_| {
                let f = Frame::from_parts(ubc().id, &rng.next().to_le_bytes()).unwrap();
                (cycle * 1000 + rng.next() % 1000, f, true)
            })
            .collect();
        let level = (100 + (cycle / 20) % 100) as u8;
        let f = genuine((cycle % 15) as u8, level);
        frames.push((cycle * 1000 + rng.next() % 900, f, false));
        sent += 1;
        frames.sort_by_key(|x| x.0);
        for (at, f, forged) in frames {
            let before = g.in_line();
            if let Some(h) = g.on_frame(ubc(), &f, forged, at, true) {
                acted += u64::from(!h.forged);
            }
            if g.in_line() > before {
                worst = worst.max(at.saturating_sub(heard_at) / 1000);
                heard_at = at;
            }
        }
        // The receiver's step, at the end of its tick of one cycle.
        while let Some(h) = g.settle() {
            acted += u64::from(!h.forged);
        }
        cycle += if rng.next().is_multiple_of(50) {
            2 + rng.next() % 3
        } else {
            1
        };
    }
    (g.forged_acted(), acted, sent, worst)
}

#[test]
fn a_late_sender_leaves_no_place_that_a_random_frame_can_fill() {
    for seed in 1..=4u64 {
        let (forged, acted, sent, worst) = late_sender(seed * 0x9E37_79B9, 50_000);
        assert_eq!(forged, 0, "seed {seed}");
        assert!(acted * 10 > sent * 9, "seed {seed}: {acted} of {sent}");
        assert!(worst <= 6, "seed {seed}: not heard for {worst} cycles");
    }
}

/// The long form: 40 seeds, 2 M genuine frames among 20 M random ones, a late sender.
#[test]
#[ignore]
fn a_late_sender_among_20_million_random_frames() {
    for seed in 1..=40u64 {
        let (forged, _, _, worst) = late_sender(seed.wrapping_mul(0x2545_F491_4F6C_DD1D), 50_000);
        assert_eq!(forged, 0, "seed {seed}");
        // A stall of four places, then a random frame that took the place of the next one.
        assert!(worst <= 8, "seed {seed}: {worst}");
    }
}
