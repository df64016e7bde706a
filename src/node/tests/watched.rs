//! Unit tests of the receiver: every transition of its table, and that nothing foreign is
//! delivered whatever comes between the sender's frames.

use super::*;
use crate::node::RoleId;
use crate::node::lockstep::fixtures::config;
use crate::wire::frame::{Frame, TxCounters, build};
use crate::wire::sig::unit_brake_command as ub;

fn ubc() -> &'static MessageDef {
    MessageDef::by_name("UnitBrakeCommand_02").expect("in the DBC")
}

/// The sender of UnitBrakeCommand_02: EBCU02, its alive counter and its key.
struct Sender {
    tx: TxCounters,
    key: Authenticator,
}

impl Sender {
    fn new(cfg: &NodeConfig) -> Self {
        Self {
            tx: TxCounters::default(),
            key: cfg.auth.of(RoleId::Ebcu(2)),
        }
    }

    /// Its frame of tick `k`, every car's pressure at `kpa`.
    fn frame(&mut self, cfg: &NodeConfig, k: u64, kpa: f64) -> Frame {
        let mut v = [0.0; ub::SIGNALS];
        v[ub::PRESSURE_CAR1] = kpa;
        let mut f = build(ubc(), &v, &mut self.tx);
        self.key.sign(ubc(), cfg.auth.fresh, k, &mut f);
        f
    }
}

/// The receiver, its liveness, and a frame stamped at `at` handed to it.
struct Rx {
    w: Watched,
    live: Liveness,
}

impl Rx {
    fn new(cfg: &NodeConfig) -> Self {
        Self {
            w: Watched::new(ubc(), cfg),
            live: Liveness::new(64),
        }
    }

    /// Frame `f` stamped at `at`, handed at the tick after: the pressure delivered, if any.
    fn offer(&mut self, at: u64, f: Frame) -> Option<f64> {
        self.live.saw(Tick(at));
        let d = self.w.accept(&Received::at_tick(Tick(at + 1), Tick(at), f));
        d.map(|d| d.v.at(ub::PRESSURE_CAR1))
    }

    fn tick(&mut self, k: u64) -> Link {
        self.live.tick(Tick(k));
        self.w.judge(&self.live)
    }
}

#[test]
fn no_data_then_init_then_valid_each_frame_delivered() {
    let cfg = config();
    let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
    assert_eq!(r.tick(1), Link::Waiting);
    assert_eq!(r.w.state(), State::NoData);
    assert_eq!(
        r.tick(40),
        Link::Waiting,
        "not armed before the first frame"
    );
    let f = s.frame(&cfg, 41, 100.0);
    assert_eq!(r.offer(41, f), Some(100.0));
    assert_eq!(r.w.state(), State::Init);
    let f = s.frame(&cfg, 42, 120.0);
    assert_eq!(r.offer(42, f), Some(120.0));
    assert_eq!(r.w.state(), State::Valid);
    assert_eq!(r.w.counts().ok, 2);
}

#[test]
fn a_foreign_frame_moves_nothing_and_is_counted() {
    let cfg = config();
    let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
    let f = s.frame(&cfg, 1, 100.0);
    r.offer(1, f);
    let g = s.frame(&cfg, 2, 120.0);
    // Another sender's key, a bit flipped, the same frame again, and one stamped late.
    let mut other = Sender {
        key: cfg.auth.of(RoleId::Ebcu(1)),
        tx: TxCounters::default(),
    };
    let mut flipped = g;
    flipped.data[3] ^= 0x10;
    for (at, bad) in [
        (2, other.frame(&cfg, 2, 900.0)),
        (2, flipped),
        (1, f),
        (3, g),
    ] {
        assert_eq!(r.offer(at, bad), None);
        assert_eq!(r.w.state(), State::Init);
    }
    let c = r.w.counts();
    assert_eq!((c.unauthentic, c.repeated, c.stale), (2, 1, 1));
    assert_eq!(r.w.foreign().frames, 4);
    assert_eq!(
        r.offer(2, g),
        Some(120.0),
        "the sender's own is still taken"
    );
}

#[test]
fn the_senders_wrong_sequence_is_invalid_until_two_good_frames() {
    let cfg = config();
    let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
    for k in 1..=3 {
        let f = s.frame(&cfg, k, 50.0);
        r.offer(k, f);
    }
    // The sender's counter jumps by 5: authentic, fresh, out of sequence.
    s.tx.catch_up(|_| 4);
    let f = s.frame(&cfg, 4, 60.0);
    assert_eq!(r.offer(4, f), None);
    assert_eq!(r.w.state(), State::Invalid { good: 0 });
    let f = s.frame(&cfg, 5, 70.0);
    assert_eq!(
        r.offer(5, f),
        None,
        "the first good one is not yet delivered"
    );
    assert_eq!(r.w.state(), State::Invalid { good: 1 });
    let f = s.frame(&cfg, 6, 80.0);
    assert_eq!(r.offer(6, f), Some(80.0));
    assert_eq!(r.w.state(), State::Valid);
}

#[test]
fn a_silent_sender_is_lost_and_comes_back_with_any_counter() {
    let cfg = config();
    let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
    for k in 1..=3 {
        let f = s.frame(&cfg, k, 50.0);
        r.offer(k, f);
        assert_eq!(r.tick(k + 1), Link::Fresh);
    }
    let timeout = u64::from(cfg.timeout_ticks);
    // Silent from tick 4 while the bus runs: lost after `timeout` alive ticks.
    for k in 5..=3 + timeout {
        assert_eq!(r.tick(k), Link::Fresh, "tick {k}");
    }
    assert_eq!(r.tick(4 + timeout), Link::Lost);
    assert_eq!(r.w.counts().timed_out, 1);
    // Back, its counter moved on by the missed ticks: Init, delivered.
    s.tx.catch_up(|_| 6);
    let f = s.frame(&cfg, 20, 90.0);
    assert_eq!(r.offer(20, f), Some(90.0));
    assert_eq!(r.w.state(), State::Init);
    assert_eq!(r.tick(21), Link::Fresh);
}

#[test]
fn an_invalid_source_times_out_and_a_lost_one_takes_only_a_good_frame() {
    let cfg = config();
    let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
    // Every frame after the first repeats its counter (a stuck sender): authentic, never in
    // sequence.
    let stuck_at = s.tx.clone();
    let f = s.frame(&cfg, 1, 50.0);
    r.offer(1, f);
    r.tick(2);
    let mut k = 2;
    let stuck = |s: &mut Sender, k: u64| {
        s.tx = stuck_at.clone();
        s.frame(&cfg, k, 50.0)
    };
    while r.tick(k) != Link::Lost {
        let f = stuck(&mut s, k);
        assert_eq!(r.offer(k, f), None);
        k += 1;
        assert!(k < 20, "never lost");
    }
    // Authentic, but its CRC is wrong (the sender's fault): a lost source stays lost.
    let mut f = s.frame(&cfg, k, 50.0);
    f.data[0] ^= 0xFF;
    s.key.sign(ubc(), cfg.auth.fresh, k, &mut f);
    assert_eq!(r.offer(k, f), None);
    assert_eq!(r.w.state(), State::Lost);
    let f = stuck(&mut s, k + 1);
    assert_eq!(r.offer(k + 1, f), Some(50.0), "any counter starts it again");
    assert_eq!(r.w.state(), State::Init);
}

#[test]
fn the_desks_frame_has_no_mac_and_a_stranger_cannot_move_its_sequence() {
    let cfg = config();
    let desk = MessageDef::by_name("DriverCommand").expect("in the DBC");
    let mut w = Watched::per_cycle(desk, &cfg);
    let mut tx = TxCounters::default();
    let v = [0.0, 0.0, 7.0, 1.0];
    let mut at = |k: u64, f: Frame| w.accept(&Received::at_tick(Tick(k + 1), Tick(k), f));
    assert!(at(1, build(desk, &v, &mut tx)).is_some());
    let mut ahead = TxCounters::default();
    ahead.catch_up(|_| 0);
    let mut stranger = build(desk, &v, &mut ahead);
    crate::wire::e2e::protect(desk.e2e_data_id.unwrap_or(0), 9, &mut stranger.data[..3]);
    assert!(
        at(2, stranger).is_none(),
        "out of sequence, and foreign: no MAC"
    );
    assert!(
        at(3, build(desk, &v, &mut tx)).is_some(),
        "the baseline did not move"
    );
}

proptest::proptest! {
    /// Whatever is put between the sender's frames (random bytes, its own earlier frames,
    /// frames under another key), exactly the sender's frames are delivered, in order.
    #[test]
    fn only_the_senders_frames_are_delivered(
        noise in proptest::collection::vec((0u8..3, proptest::num::u64::ANY), 0..120),
    ) {
        let cfg = config();
        let (mut s, mut r) = (Sender::new(&cfg), Rx::new(&cfg));
        let mut other = Sender { key: cfg.auth.of(RoleId::Tcu(3)), tx: TxCounters::default() };
        let mut sent = Vec::new();
        let mut got = Vec::new();
        let mut noise = noise.into_iter();
        for k in 1..=60u64 {
            let kpa = (k * 7 % 1000) as f64;
            let f = s.frame(&cfg, k, kpa);
            sent.push((k, f));
            for _ in 0..2 {
                let Some((kind, x)) = noise.next() else { break };
                let bad = match kind {
                    0 => {
                        let mut b = f;
                        for (i, d) in b.data.iter_mut().take(16).enumerate() {
                            *d = (x >> (i % 8 * 8)) as u8;
                        }
                        b
                    }
                    // One of its earlier frames (the current one is its own).
                    1 if sent.len() > 1 => sent[(x % (sent.len() as u64 - 1)) as usize].1,
                    1 => continue,
                    _ => other.frame(&cfg, k, 999.0),
                };
                proptest::prop_assert!(r.offer(k, bad).is_none());
            }
            if let Some(p) = r.offer(k, f) {
                got.push(p);
            }
        }
        let want: Vec<f64> = (1..=60u64).map(|k| (k * 7 % 1000) as f64).collect();
        proptest::prop_assert_eq!(got, want);
    }
}
