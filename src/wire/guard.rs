//! The receiver a safety message needs on a bus where anyone may send: E2E Profile 1, the DBC's
//! plausibility, and a sequence that follows the genuine sender.
//!
//! **Why more than Profile 1.** A node babbling random data on a safety ID gets 1 frame in 256
//! through the CRC. A receiver that takes whatever passes the CRC next in line (the plain
//! [`e2e::Receiver`](super::e2e::Receiver)) then follows the impostor's counter and rejects the
//! genuine stream until it times out, and may act on the impostor's data. The guard:
//! - checks the DBC's plausibility ([`plausible`]) after the CRC;
//! - moves its sequence only on frames it acts on, so an impostor does not drag it along;
//! - treats two different frames for one place in the sequence as a conflict: neither is acted
//!   on (the genuine stream loses one frame, which the counter window absorbs);
//! - while the ID is *contested* (a foreign frame — bad CRC, implausible, conflicting — among
//!   the last [`CALM_FRAMES`] frames), acts on a frame only when its successor in the sequence
//!   arrives. An impostor's frame then needs an impostor's successor, and in between the
//!   genuine frame for the same place arrives and makes a conflict. The price is one cycle of
//!   latency while contested, and none otherwise;
//! - keeps the sender's schedule ([`schedule`]): a sender is late, never early, so a frame
//!   that comes more than half a cycle before its place is due (a recording replayed a place
//!   or two ahead) is held, confirms nothing, and gives way to a frame in its time;
//! - acts on a held frame only if it lies between the last frame acted on and its successor
//!   ([`plausible::between`]): a late sender leaves places unsent, and a random frame that
//!   fills one with the right CRC and counter lands between its neighbours with p ≈ 1/16 a
//!   signal;
//! - delivers a frame it acted on at the end of its tick ([`settle`]): another frame for the
//!   same place in that tick (a recording replayed in phase) undoes it;
//! - closes every place two frames claimed in a conflict for [`DISPUTE_CYCLES`] cycles;
//! - re-synchronises after a counter jump only on two frames in a row.
//!
//! Who really sent a frame is the caller's knowledge (the virtual bus has it): the guard is
//! told, and counts the forged frames it acted on, which must stay zero.

use super::e2e::{self, COUNTER_MODULO, Class, Counts};
use super::frame::Frame;
use super::{MessageDef, plausible};
use held::Delivered;
pub use held::{Foreign, Held};
pub use schedule::ARMED_AFTER;
use schedule::Schedule;
use settle::Queue;

mod dispute;
mod early;
mod held;
mod rejoin;
mod schedule;
mod settle;

const RECENT: usize = 4;

/// Cycles without a frame taken before a second sequence may replace the line.
const RESYNC_QUIET_CYCLES: u64 = 3;

/// Cycles for which a place two frames claimed stays closed: long enough that a recording
/// replayed a place behind cannot take the place whose genuine frame it conflicted with.
const DISPUTE_CYCLES: u64 = 3;

/// Valid in-sequence frames after the last foreign one before the ID is calm again.
pub const CALM_FRAMES: u32 = 16;

#[derive(Debug, Clone)]
pub struct Guard {
    data_id: u16,
    max_lost: u8,
    /// The least stamp difference between a frame and its successor: the genuine sender sends
    /// one a cycle, so this is most of a cycle.
    min_gap: u64,
    cycle: u64,
    /// The last frame acted on.
    acted: Option<Held>,
    /// A frame waiting for its successor (contested only).
    pending: Option<Held>,
    /// The last CRC-valid, plausible frames not acted on (counter, stamp): out of the window,
    /// or in a conflict. A frame that follows one of them, at a later stamp, is back in line.
    recent: [Option<(u8, u64)>; RECENT],
    next_recent: usize,
    /// Whether `recent` or `disputed` holds anything: most frames are acted on with both empty,
    /// and clearing them was a tenth of a guard's work.
    marked: bool,
    /// The places in the sequence that frames in a conflict claimed, by counter, with the
    /// stamp of the conflict: nothing more is taken for them until the last frame acted on
    /// moves on, or [`DISPUTE_CYCLES`] pass.
    disputed: [Option<u64>; COUNTER_MODULO as usize],
    /// The source is judged lost by its receiver: a frame that comes back must show a counter
    /// that moved on with the time.
    silence: bool,
    /// Back from a silence: only two frames in a row, a cycle apart, bring the sender back.
    rejoin: bool,
    calm: u32,
    counts: Counts,
    foreign: Foreign,
    forged_acted: u64,
    /// Frames taken into the line (acted on, or waiting for a successor): the sender's signs
    /// of life, which a timeout judges.
    in_line: u64,
    /// The stamp of the last frame taken into the line.
    taken_at: Option<u64>,
    /// When the sender's frames can come.
    schedule: Schedule,
    /// The waiting frame came before its place was due.
    pending_early: bool,
    /// The frames acted on in this tick (several, for a receiver that fell behind), until the
    /// end of the tick: a twin undoes one, and every one acted on after it.
    settling: Queue,
    /// A frame whose tick ended while another was judged: the caller's to act on now.
    ready: Option<Held>,
    acts: u64,
    delivered: Delivered,
}

/// How many places `to` is after `from` in the counter's cycle.
fn step(from: u8, to: u8) -> u8 {
    // Counters the guard holds are below the modulo (a frame's is checked on arrival): a
    // subtraction then does it, where the remainders were a tenth of a judgement.
    if from < COUNTER_MODULO && to < COUNTER_MODULO {
        return if to >= from {
            to - from
        } else {
            to + COUNTER_MODULO - from
        };
    }
    (to + COUNTER_MODULO - from % COUNTER_MODULO) % COUNTER_MODULO
}

impl Guard {
    /// The guard of one message; stamps will come in some unit (µs, ticks) in which the
    /// genuine sender's cycle is `cycle`.
    pub fn new(data_id: u16, max_lost: u8, cycle: u64) -> Self {
        Self {
            data_id,
            max_lost,
            min_gap: (cycle * 3 / 4).max(1),
            cycle: cycle.max(1),
            acted: None,
            pending: None,
            recent: [None; RECENT],
            next_recent: 0,
            marked: false,
            disputed: [None; COUNTER_MODULO as usize],
            silence: false,
            rejoin: false,
            // Calm from the start: on SocketCAN the stamps are arrival times, and a contested
            // start (a first frame waiting ¾ of a cycle for its successor) let the receivers'
            // wake jitter reject genuine successors as too soon (false timeouts on vcan0).
            calm: CALM_FRAMES,
            counts: Counts::default(),
            foreign: Foreign::default(),
            forged_acted: 0,
            in_line: 0,
            taken_at: None,
            schedule: Schedule::new(cycle),
            pending_early: false,
            settling: Queue::default(),
            ready: None,
            acts: 0,
            delivered: Delivered::default(),
        }
    }

    pub fn counts(&self) -> Counts {
        self.counts
    }
    pub fn foreign(&self) -> Foreign {
        self.foreign
    }
    pub fn forged_acted(&self) -> u64 {
        self.forged_acted
    }
    /// Frames taken into the line so far: one more after a call means the sender was heard,
    /// even while its frame waits for a successor.
    pub fn in_line(&self) -> u64 {
        self.in_line
    }
    /// Frames acted on so far (delivered, settling, or undone by a twin).
    pub fn acts(&self) -> u64 {
        self.acts
    }
    /// Whether a frame waits for its successor.
    pub fn waiting(&self) -> bool {
        self.pending.is_some()
    }
    pub fn contested(&self) -> bool {
        self.calm < CALM_FRAMES
    }
    /// The last frame acted on (for the caller's own plausibility against history).
    pub fn last_acted(&self) -> Option<&Frame> {
        self.acted.as_ref().map(|h| &h.frame)
    }

    /// Judges one frame of `msg`; `plausible` is the caller's own verdict on its content
    /// (history, the model). Gives the frame to act on now, if any: this one, or while
    /// contested the one it confirms.
    pub fn on_frame(
        &mut self,
        msg: &MessageDef,
        f: &Frame,
        forged: bool,
        at: u64,
        plausible: bool,
    ) -> Option<Held> {
        let payload = f.payload();
        let (Some(&crc), Some(&b1)) = (payload.first(), payload.get(1)) else {
            self.reject(Class::CrcOrDataId, at);
            return None;
        };
        let counter = b1 & 0x0F;
        if crc != e2e::crc(self.data_id, payload) || counter >= COUNTER_MODULO {
            self.reject(Class::CrcOrDataId, at);
            return None;
        }
        if !plausible || plausible::check(msg, payload).is_err() {
            self.reject(Class::Implausible, at);
            return None;
        }
        let cand = Held {
            counter,
            frame: *f,
            forged,
            at,
            by: counter,
        };
        if self.delivered.claim(&cand) {
            self.forged_acted = self.forged_acted.saturating_sub(1);
        }
        if self.twin(&cand) {
            return None;
        }
        if self.is_disputed(counter, at) {
            self.remember(&cand);
            self.reject(Class::Conflicting, at);
            return None;
        }
        if self.silence || self.rejoin {
            self.rejoin(cand);
        } else {
            self.judge(msg, cand);
        }
        self.ready.take()
    }

    fn judge(&mut self, msg: &MessageDef, cand: Held) {
        match self.pending.take() {
            Some(p) if self.pending_early => self.after_early(msg, p, cand),
            Some(p) => self.after_pending(msg, p, cand),
            None => self.in_sequence(cand),
        }
    }

    /// Whether the source is judged silent (lost) by its receiver's timeout.
    pub fn set_silent(&mut self, silent: bool) {
        self.silence = silent;
    }

    fn reject(&mut self, class: Class, at: u64) {
        self.counts.add(class);
        self.foreign.frames += 1;
        self.foreign.first.get_or_insert(at);
        self.foreign.last = at;
        self.calm = 0;
    }

    /// In the counter window of the last frame acted on, or as far on as the time since it.
    fn follows(&self, from: &Held, cand: &Held) -> bool {
        let d = step(from.counter, cand.counter);
        d != 0 && (d <= 1 + self.max_lost || self.timely(from, cand))
    }

    fn in_window(&self, counter: u8) -> bool {
        self.acted
            .is_none_or(|a| (1..=1 + self.max_lost).contains(&step(a.counter, counter)))
    }

    /// A frame with nothing pending: the next in line, a repeat, or out of the window.
    fn in_sequence(&mut self, cand: Held) {
        let Some(a) = self.acted else {
            self.counts.add(Class::Ok);
            return self.take(cand);
        };
        match step(a.counter, cand.counter) {
            0 if a.frame == cand.frame => {
                self.second_source(Class::Repeated);
                // The genuine sender's own frame, byte for byte, after a copy that came first:
                // what was acted on is what the sender sent.
                if a.forged && !cand.forged {
                    self.forged_acted = self.forged_acted.saturating_sub(1);
                    self.acted = Some(Held { forged: false, ..a });
                }
            }
            // The same place with other data: the acted one may be the impostor's; the
            // sequence stays, and this one is not acted on.
            0 => self.conflict(&a, &cand),
            d if self.follows(&a, &cand) => {
                self.counts.add(if d == 1 {
                    Class::Ok
                } else {
                    Class::OutOfSequence { lost: d - 1 }
                });
                self.take(cand)
            }
            d => {
                if self.resyncs(&cand) {
                    return self.resync(cand);
                }
                self.counts.add(Class::OutOfSequence { lost: d - 1 });
                self.remember(&cand);
            }
        }
    }

    /// A frame after one that waits for its successor. The successor must come at a later
    /// stamp: the genuine sender sends one frame a cycle, so a "successor" in the same tick is
    /// an impostor's.
    fn after_pending(&mut self, msg: &MessageDef, p: Held, cand: Held) {
        match step(p.counter, cand.counter) {
            0 if p.frame == cand.frame => self.repeat_pending(p, cand),
            // Its successor, or the next after a frame or two lost, a cycle or more later.
            d if self.follows(&p, &cand) && self.in_time(&p, &cand) => {
                if !self.between(msg, &p, &cand) {
                    return self.drop_pending(p, cand, Class::Implausible);
                }
                self.confirm(p, cand, d)
            }
            d if (1..=1 + self.max_lost).contains(&d) => {
                self.pending = Some(p);
                self.remember(&cand);
                self.reject(Class::Conflicting, cand.at);
            }
            // Another frame for the place the waiting one claims: one of them is an impostor.
            0 => self.conflict(&p, &cand),
            _ if self.resyncs(&cand) => {
                self.remember(&p);
                self.resync(cand)
            }
            _ if self.in_window(cand.counter) => self.conflict(&p, &cand),
            d => {
                self.counts.add(Class::OutOfSequence { lost: d - 1 });
                self.remember(&cand);
                self.pending = Some(p);
            }
        }
    }

    /// The waiting frame again, byte for byte: it stays waiting, forged only if both copies
    /// were.
    fn repeat_pending(&mut self, p: Held, cand: Held) {
        self.second_source(Class::Repeated);
        self.pending = Some(Held {
            forged: p.forged && cand.forged,
            ..p
        });
    }

    /// `cand`, `d` places on, confirms the waiting `p`: `p` is acted on, and `cand` taken.
    fn confirm(&mut self, p: Held, cand: Held, d: u8) {
        self.counts.add(if d == 1 {
            Class::Ok
        } else {
            Class::OutOfSequence { lost: d - 1 }
        });
        self.act(Held {
            by: cand.counter,
            ..p
        });
        self.take(cand);
    }

    /// Acts on a frame if the ID is calm and the frame came in its time (delivered at the end
    /// of its tick); holds it for its successor if contested, or if it came before its place
    /// was due.
    fn take(&mut self, cand: Held) {
        self.in_line += 1;
        self.taken_at = Some(cand.at);
        let (contested, early) = (self.contested(), self.early(&cand));
        if contested {
            self.calm += 1;
        }
        // The first frame of a line waits for its successor too (AUTOSAR's E2E state machine
        // asks for frames in a row before a link is valid): a recording that started before
        // the sender would otherwise own the line, and its first frame be acted on.
        if contested || early || self.acted.is_none() {
            self.pending = Some(cand);
            self.pending_early = early;
        } else {
            self.act(cand);
        }
    }
}

#[cfg(test)]
mod tests;
