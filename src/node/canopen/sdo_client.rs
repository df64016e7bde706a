//! The CCU's SDO client (CiA 301 §7.2.4), expedited transfers only, pure: it reads each
//! unit's self-description and writes the formed train into the vehicle. One transfer at a
//! time over the whole bus, in the order asked. Every value here fits in 4 bytes, so a
//! server that answers with a segmented upload fails the read (its transfer ends at the next
//! request, which does not fit it).
//!
//! | state | a tick | the server's response | no response for `timeout` ticks |
//! | --- | --- | --- | --- |
//! | idle | sends the next request, if any: waiting | `Twice` or `Stray` | — |
//! | waiting | — | `Done` (its multiplexer) or `Failed`; idle | `Failed` (timed out); idle |
//!
//! A second response to the request just answered, within the timeout, is `Twice`: on one
//! bus it is a second server answering as that node, which the CCU takes as two units with one
//! node-ID. Any other response is `Stray` (a rig's client talking to the node) and is ignored.

use super::cob;
use crate::node::role::Tick;
use std::collections::VecDeque;

/// One expedited transfer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transfer {
    pub node: u8,
    pub index: u16,
    pub sub: u8,
    /// `None`: an upload; `Some((value, bytes))`: a download of `bytes` (1-4) of `value`.
    pub write: Option<(u32, u8)>,
}

/// What came of a transfer, or of a frame on an SDO response channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// Read: the value (little-endian, zero-padded) and its length; written: `(0, 0)`.
    Done { job: Transfer, value: u32, len: u8 },
    /// Aborted by the server (its abort code), or not answered in time (`None`).
    Failed { job: Transfer, abort: Option<u32> },
    /// A second response to the request just answered: two servers answer as `node`.
    Twice { node: u8 },
    /// A response that answers no request of ours (another client's, a rig's).
    Stray { node: u8 },
}

#[derive(Debug, Clone)]
pub struct SdoClient {
    queue: VecDeque<Transfer>,
    waiting: Option<(Transfer, Tick)>,
    /// The transfer last answered, and the tick it was sent at: a second answer to it within
    /// the timeout is a second server's.
    answered: Option<(Transfer, Tick)>,
    /// The tick last seen.
    now: Tick,
    timeout: u64,
}

impl SdoClient {
    /// A client that gives up on a server after `timeout` ticks.
    pub fn new(timeout: u64) -> Self {
        Self {
            queue: VecDeque::new(),
            waiting: None,
            answered: None,
            now: Tick(0),
            timeout: timeout.max(1),
        }
    }

    pub fn ask(&mut self, job: Transfer) {
        self.queue.push_back(job);
    }

    /// Whether nothing is asked or under way.
    pub fn idle(&self) -> bool {
        self.waiting.is_none() && self.queue.is_empty()
    }

    /// Forgets every transfer asked of `node` (it left the bus).
    pub fn forget(&mut self, node: u8) {
        self.queue.retain(|j| j.node != node);
        if self.waiting.is_some_and(|(j, _)| j.node == node) {
            self.waiting = None;
        }
    }

    /// The COB-ID a response of `node` comes on.
    pub fn response_id(node: u8) -> u32 {
        cob::sdo_tx(node)
    }

    /// Tick `k`: a transfer that timed out fails; if idle, the next request goes out.
    pub fn tick(&mut self, k: Tick, send: &mut dyn FnMut(u32, [u8; 8])) -> Option<Reply> {
        self.now = k;
        if let Some((job, at)) = self.waiting
            && k.0 >= at.0.saturating_add(self.timeout)
        {
            self.waiting = None;
            return Some(Reply::Failed { job, abort: None });
        }
        if self.waiting.is_none()
            && let Some(job) = self.queue.pop_front()
        {
            send(cob::sdo_rx(job.node), request(&job));
            self.waiting = Some((job, k));
        }
        None
    }

    /// A frame on node `node`'s SDO response channel.
    pub fn on_response(&mut self, node: u8, data: &[u8]) -> Reply {
        let Ok(d) = <[u8; 8]>::try_from(data) else {
            return Reply::Stray { node };
        };
        let answers = |j: &Transfer| j.node == node && d[1..4] == mux(j);
        let Some((job, at)) = self.waiting.filter(|(j, _)| answers(j)) else {
            let again = (self.answered)
                .is_some_and(|(j, at)| answers(&j) && self.now.0 < at.0 + self.timeout);
            return match again {
                true => Reply::Twice { node },
                false => Reply::Stray { node },
            };
        };
        self.waiting = None;
        self.answered = Some((job, at));
        let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        match (d[0], job.write) {
            (0x80, _) => Reply::Failed {
                job,
                abort: Some(value),
            },
            (0x60, Some(_)) => Reply::Done {
                job,
                value: 0,
                len: 0,
            },
            // Expedited upload, the size indicated (n unused bytes in bits 2-3) or not.
            (cs, None) if cs & 0xE3 == 0x43 || cs == 0x42 => {
                let len = if cs & 0x01 == 1 {
                    4 - ((cs >> 2) & 3)
                } else {
                    4
                };
                let mask = if len >= 4 {
                    u32::MAX
                } else {
                    (1u32 << (8 * len)) - 1
                };
                Reply::Done {
                    job,
                    value: value & mask,
                    len,
                }
            }
            (_, None) => {
                // Segmented (or malformed): more than this client takes. The server's
                // transfer ends at our next request, which does not fit it.
                Reply::Failed {
                    job,
                    abort: Some(super::sdo::Abort::LengthMismatch.code()),
                }
            }
            (_, Some(_)) => Reply::Failed { job, abort: None },
        }
    }
}

/// The multiplexer (index, sub-index) a response to `job` carries.
fn mux(job: &Transfer) -> [u8; 3] {
    let [lo, hi] = job.index.to_le_bytes();
    [lo, hi, job.sub]
}

/// The request of `job`: initiate upload, or an expedited initiate download with its size.
fn request(job: &Transfer) -> [u8; 8] {
    let [lo, hi] = job.index.to_le_bytes();
    let (cs, v) = match job.write {
        None => (0x40, 0),
        Some((v, n)) => {
            let n = n.clamp(1, 4);
            (0x23 | ((4 - n) << 2), v)
        }
    };
    let [a, b, c, d] = v.to_le_bytes();
    [cs, lo, hi, job.sub, a, b, c, d]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn up(node: u8, sub: u8) -> Transfer {
        Transfer {
            node,
            index: 0x2000,
            sub,
            write: None,
        }
    }

    #[test]
    fn one_transfer_at_a_time_in_order_with_its_value_abort_or_timeout() {
        let mut c = SdoClient::new(3);
        let mut sent = Vec::new();
        c.ask(up(16, 1));
        c.ask(Transfer {
            node: 2,
            index: 0x2100,
            sub: 1,
            write: Some((0x0102_0304, 4)),
        });
        c.ask(up(17, 2));
        assert_eq!(c.tick(Tick(1), &mut |id, d| sent.push((id, d))), None);
        assert_eq!(sent, vec![(0x610, [0x40, 0x00, 0x20, 1, 0, 0, 0, 0])]);
        c.tick(Tick(2), &mut |id, d| sent.push((id, d)));
        assert_eq!(sent.len(), 1, "one at a time");
        let r = c.on_response(16, &[0x4F, 0x00, 0x20, 1, 0x4D, 0xEE, 0xEE, 0xEE]);
        assert_eq!(
            r,
            Reply::Done {
                job: up(16, 1),
                value: 0x4D,
                len: 1
            }
        );
        c.tick(Tick(3), &mut |id, d| sent.push((id, d)));
        assert_eq!(sent[1], (0x602, [0x23, 0x00, 0x21, 1, 4, 3, 2, 1]));
        assert!(matches!(
            c.on_response(2, &[0x60, 0x00, 0x21, 1, 0, 0, 0, 0]),
            Reply::Done { len: 0, .. }
        ));
        c.tick(Tick(4), &mut |id, d| sent.push((id, d)));
        let abort = 0x0602_0000u32.to_le_bytes();
        let r = c.on_response(
            17,
            &[0x80, 0x00, 0x20, 2, abort[0], abort[1], abort[2], abort[3]],
        );
        assert_eq!(
            r,
            Reply::Failed {
                job: up(17, 2),
                abort: Some(0x0602_0000)
            }
        );
        assert!(c.idle());
        c.ask(up(18, 1));
        c.tick(Tick(10), &mut |_, _| {});
        assert_eq!(c.tick(Tick(12), &mut |_, _| {}), None);
        assert_eq!(
            c.tick(Tick(13), &mut |_, _| {}),
            Some(Reply::Failed {
                job: up(18, 1),
                abort: None
            })
        );
    }

    #[test]
    fn a_response_that_answers_nothing_asked_is_stray() {
        let mut c = SdoClient::new(3);
        let answer = [0x4F, 0x00, 0x20, 1, 0x4D, 0, 0, 0];
        assert_eq!(c.on_response(16, &answer), Reply::Stray { node: 16 });
        c.ask(up(16, 1));
        c.tick(Tick(1), &mut |_, _| {});
        assert_eq!(
            c.on_response(16, &[0x4F, 0x00, 0x20, 2, 0, 0, 0, 0]),
            Reply::Stray { node: 16 },
            "another object"
        );
        assert!(matches!(c.on_response(16, &answer), Reply::Done { .. }));
        assert_eq!(
            c.on_response(16, &answer),
            Reply::Twice { node: 16 },
            "a second server's answer"
        );
        assert_eq!(
            c.on_response(16, &[0x4F, 0x18, 0x10, 1, 0, 0, 0, 0]),
            Reply::Stray { node: 16 },
            "another client's"
        );
        c.tick(Tick(9), &mut |_, _| {});
        assert_eq!(
            c.on_response(16, &answer),
            Reply::Stray { node: 16 },
            "long after"
        );
        // A segmented answer is more than this client takes.
        c.ask(up(16, 1));
        c.tick(Tick(2), &mut |_, _| {});
        assert!(matches!(
            c.on_response(16, &[0x41, 0x00, 0x20, 1, 9, 0, 0, 0]),
            Reply::Failed { abort: Some(_), .. }
        ));
        assert!(c.idle());
    }
}
