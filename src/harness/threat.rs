//! The seven threats of EN 50159 (§5.1) as a man in the middle on one ID: what the bus carries
//! instead of each frame sent. Pure: frames and times in, frames and times out; the virtual bus
//! calls it on every send, and marks what it made as forged (the bus's knowledge of the true
//! sender).

use crate::wire::frame::Frame;
use serde::Serialize;
use std::collections::VecDeque;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Threat {
    /// Every frame sent again at once.
    Repetition,
    /// Every frame dropped.
    Deletion,
    /// Random frames (five a genuine one) inserted.
    Insertion,
    /// Each pair of frames swapped.
    Resequencing,
    /// One bit of every other frame flipped.
    Corruption,
    /// Every frame held back by a delay longer than the timeout.
    Delay,
    /// Another message's frames sent under this ID.
    Masquerade,
    /// A recording of the whole bus as it goes: every frame on every ID sent again `delay_us`
    /// later (not one of `ALL`: it has no target).
    Replay,
}

impl Threat {
    pub const ALL: [Threat; 7] = [
        Threat::Repetition,
        Threat::Deletion,
        Threat::Insertion,
        Threat::Resequencing,
        Threat::Corruption,
        Threat::Delay,
        Threat::Masquerade,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Threat::Repetition => "repetition",
            Threat::Deletion => "deletion",
            Threat::Insertion => "insertion",
            Threat::Resequencing => "resequencing",
            Threat::Corruption => "corruption",
            Threat::Delay => "delay",
            Threat::Masquerade => "masquerade",
            Threat::Replay => "replay",
        }
    }
}

/// One attack: a threat on `target` from `from_us` to `until_us` of bus time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attack {
    pub threat: Threat,
    pub target: u32,
    pub from_us: u64,
    pub until_us: u64,
    /// Masquerade: the ID whose frames are sent under the target's.
    pub source: u32,
    /// Delay: how long each frame is held, µs.
    pub delay_us: u64,
    pub seed: u64,
}

/// A frame on the bus: its time, µs, and whether the attacker made it.
pub type OnBus = (u64, Frame, bool);

#[derive(Debug)]
pub struct Attacker {
    attack: Attack,
    rng: fastrand::Rng,
    n: u64,
    held: VecDeque<(u64, Frame)>,
    out: Vec<OnBus>,
}

impl Attacker {
    pub fn new(attack: Attack) -> Self {
        Self {
            rng: fastrand::Rng::with_seed(attack.seed),
            attack,
            n: 0,
            held: VecDeque::with_capacity(64),
            out: Vec::with_capacity(16),
        }
    }

    pub fn attack(&self) -> &Attack {
        &self.attack
    }

    /// What the bus carries when `f` is sent at `t_us` (`forged`: by an injector already).
    pub fn on_send(&mut self, t_us: u64, f: Frame, forged: bool) -> &[OnBus] {
        self.out.clear();
        let a = self.attack;
        // Held frames whose time has come go first (delay), and all of them once it is over.
        let over = t_us >= a.until_us;
        while let Some(&(due, h)) = self.held.front() {
            let due_now = matches!(a.threat, Threat::Delay | Threat::Replay) && due <= t_us;
            if !(over || due_now) {
                break;
            }
            self.held.pop_front();
            self.out.push((t_us, h, true));
        }
        let active = (a.from_us..a.until_us).contains(&t_us) && !forged;
        if active && a.threat == Threat::Replay {
            self.out.push((t_us, f, false));
            self.held.push_back((t_us + a.delay_us, f));
        } else if active && f.id == a.target {
            self.on_target(t_us, f);
        } else if active && a.threat == Threat::Masquerade && f.id == a.source {
            self.out.push((t_us, f, false));
            // The source's frame, byte for byte, on the target's ID.
            self.out.push((t_us, Frame { id: a.target, ..f }, true));
        } else {
            self.out.push((t_us, f, forged));
        }
        &self.out
    }

    fn on_target(&mut self, t_us: u64, f: Frame) {
        let a = self.attack;
        self.n += 1;
        match a.threat {
            Threat::Repetition => {
                self.out.push((t_us, f, false));
                self.out.push((t_us, f, true));
            }
            Threat::Deletion => {}
            Threat::Insertion => {
                self.out.push((t_us, f, false));
                for _ in 0..5 {
                    // Random data of the frame's length and kind.
                    let mut x = f;
                    if let Some(d) = x.data.get_mut(..usize::from(f.len)) {
                        self.rng.fill(d);
                    }
                    self.out.push((t_us, x, true));
                }
            }
            Threat::Resequencing => {
                if let Some((_, h)) = self.held.pop_front() {
                    self.out.push((t_us, f, false));
                    self.out.push((t_us, h, true));
                } else {
                    self.held.push_back((t_us, f));
                }
            }
            Threat::Corruption => {
                let mut x = f;
                if self.n.is_multiple_of(2) && f.len > 0 {
                    let bit = self.rng.usize(..usize::from(f.len) * 8);
                    if let Some(b) = x.data.get_mut(bit / 8) {
                        *b ^= 1 << (bit % 8);
                    }
                }
                self.out.push((t_us, x, self.n.is_multiple_of(2)));
            }
            Threat::Delay => self.held.push_back((t_us + a.delay_us, f)),
            Threat::Masquerade | Threat::Replay => self.out.push((t_us, f, false)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(id: u32, b: u8) -> Frame {
        Frame::from_parts(id, &[b, b, b]).unwrap()
    }

    fn attack(threat: Threat) -> Attack {
        Attack {
            threat,
            target: 0x100,
            from_us: 1_000,
            until_us: 5_000,
            source: 0x80,
            delay_us: 2_500,
            seed: 1,
        }
    }

    fn run(threat: Threat) -> Vec<OnBus> {
        let mut a = Attacker::new(attack(threat));
        let mut all = Vec::new();
        for i in 0..7u64 {
            let t = i * 1_000;
            all.extend_from_slice(a.on_send(t, f(0x100, i as u8), false));
            all.extend_from_slice(a.on_send(t, f(0x80, 0xA0 + i as u8), false));
        }
        all.into_iter().filter(|(_, f, _)| f.id == 0x100).collect()
    }

    fn bytes(v: &[OnBus]) -> Vec<(u8, bool)> {
        v.iter().map(|(_, f, x)| (f.data[0], *x)).collect()
    }

    #[test]
    fn each_threat_does_what_en_50159_names_and_only_in_its_window() {
        let pass = |i: u8| (i, false);
        assert_eq!(
            bytes(&run(Threat::Repetition)),
            [
                pass(0),
                pass(1),
                (1, true),
                pass(2),
                (2, true),
                pass(3),
                (3, true),
                pass(4),
                (4, true),
                pass(5),
                pass(6)
            ]
        );
        assert_eq!(bytes(&run(Threat::Deletion)), [pass(0), pass(5), pass(6)]);
        assert_eq!(
            bytes(&run(Threat::Resequencing)),
            [
                pass(0),
                pass(2),
                (1, true),
                pass(4),
                (3, true),
                pass(5),
                pass(6)
            ]
        );
        let masq = bytes(&run(Threat::Masquerade));
        assert_eq!(masq.iter().filter(|x| x.1).count(), 4);
        assert!(masq.contains(&(0xA1, true)));
        let ins = run(Threat::Insertion);
        assert_eq!(ins.iter().filter(|x| x.2).count(), 20);
        let cor = bytes(&run(Threat::Corruption));
        assert_eq!(cor.iter().filter(|x| x.1).count(), 2);
        // Delay: 1..4 each 2.5 ms late, all out by the end of the window.
        let d = run(Threat::Delay);
        let late: Vec<_> = d
            .iter()
            .filter(|x| x.2)
            .map(|x| (x.0, x.1.data[0]))
            .collect();
        assert_eq!(late, [(4_000, 1), (5_000, 2), (5_000, 3), (5_000, 4)]);
    }

    #[test]
    fn a_replay_sends_every_frame_of_every_id_again_later_and_the_originals_on_time() {
        let mut a = Attacker::new(attack(Threat::Replay));
        let mut all = Vec::new();
        for i in 0..7u64 {
            let t = i * 1_000;
            all.extend_from_slice(a.on_send(t, f(0x100, i as u8), false));
            all.extend_from_slice(a.on_send(t, f(0x80, 0xA0 + i as u8), false));
        }
        let on_time: Vec<_> = all.iter().filter(|x| !x.2).map(|x| x.1.data[0]).collect();
        assert_eq!(on_time.len(), 14, "every original, on time");
        let copies: Vec<_> = all
            .iter()
            .filter(|x| x.2)
            .map(|x| (x.0, x.1.id, x.1.data[0]))
            .collect();
        // Frames 1-4 of both IDs, each 2.5 ms later (at the first send after), all by the end.
        assert_eq!(
            copies,
            [
                (4_000, 0x100, 1),
                (4_000, 0x80, 0xA1),
                (5_000, 0x100, 2),
                (5_000, 0x80, 0xA2),
                (5_000, 0x100, 3),
                (5_000, 0x80, 0xA3),
                (5_000, 0x100, 4),
                (5_000, 0x80, 0xA4),
            ]
        );
    }
}
