//! The heartbeat consumer (CiA 301 §7.2.8.3.2.2, object 0x1016): for each producer a node
//! watches, its consumer time, and the producer's state as its last heartbeat said. Pure and in
//! ticks, as the roles' receivers are: a producer is lost when no heartbeat came for more than
//! its consumer time, counted in the ticks the bus was alive in (`node::liveness`), so that the
//! consumer's own stall never makes a producer lost.
//!
//! | producer | a heartbeat | no heartbeat for the consumer time |
//! | --- | --- | --- |
//! | `Unheard` (not armed: CiA 301 starts the timer at the first heartbeat) | `Heard(state)` | stays |
//! | `Heard(state)` | `Heard(its state)` | `Lost` (a heartbeat event: EMCY 0x8130) |
//! | `Lost` | `Heard(its state)` (back) | stays |

use super::nmt::State;
use crate::node::Tick;

/// What a consumer knows of one producer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Producer {
    Unheard,
    Heard(State),
    Lost,
}

/// A change the consumer reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    None,
    /// The producer's state is new (its first heartbeat, a state change, or back from lost).
    State(State),
    Lost,
}

/// One entry of 0x1016: a producer's node-ID and its consumer time in alive ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Consumer {
    pub node: u8,
    pub ticks: u64,
    producer: Producer,
    /// The alive tick the last heartbeat came in.
    last: u64,
}

impl Consumer {
    /// A consumer of node `node`'s heartbeat, lost after more than `ticks` alive ticks without
    /// one (CiA 301 gives it in ms: the node converts it once, at its tick).
    pub fn new(node: u8, ticks: u64) -> Self {
        Self {
            node,
            ticks: ticks.max(1),
            producer: Producer::Unheard,
            last: 0,
        }
    }

    pub fn producer(&self) -> Producer {
        self.producer
    }

    /// A heartbeat from node `from` with byte `b`, in alive tick `alive` (`Tick` of
    /// `Liveness`'s count of ticks the bus was alive in).
    pub fn on_heartbeat(&mut self, from: u8, b: u8, alive: Tick) -> Change {
        let Some(state) = State::of_heartbeat(b).filter(|_| from == self.node) else {
            return Change::None;
        };
        self.last = alive.0;
        let before = self.producer;
        self.producer = Producer::Heard(state);
        if before == Producer::Heard(state) {
            Change::None
        } else {
            Change::State(state)
        }
    }

    /// At alive tick `alive`: whether the producer is now lost.
    pub fn judge(&mut self, alive: Tick) -> Change {
        match self.producer {
            Producer::Heard(_) if alive.0.saturating_sub(self.last) > self.ticks => {
                self.producer = Producer::Lost;
                Change::Lost
            }
            _ => Change::None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OP: u8 = 0x05;

    #[test]
    fn a_producer_is_armed_by_its_first_heartbeat_and_lost_after_its_time() {
        let mut c = Consumer::new(18, 3);
        assert_eq!(
            c.judge(Tick(100)),
            Change::None,
            "not armed before a heartbeat"
        );
        assert_eq!(c.producer(), Producer::Unheard);
        assert_eq!(
            c.on_heartbeat(18, OP, Tick(100)),
            Change::State(State::Operational)
        );
        assert_eq!(c.on_heartbeat(18, OP, Tick(101)), Change::None);
        assert_eq!(c.judge(Tick(104)), Change::None, "3 ticks: not yet");
        assert_eq!(c.judge(Tick(105)), Change::Lost);
        assert_eq!(c.judge(Tick(106)), Change::None, "lost once");
        assert_eq!(c.producer(), Producer::Lost);
        assert_eq!(
            c.on_heartbeat(18, 0x7F, Tick(107)),
            Change::State(State::PreOperational),
            "back, in its state"
        );
    }

    #[test]
    fn another_nodes_heartbeat_or_a_byte_that_is_no_state_changes_nothing() {
        let mut c = Consumer::new(18, 3);
        assert_eq!(c.on_heartbeat(19, OP, Tick(1)), Change::None);
        assert_eq!(c.on_heartbeat(18, 0x06, Tick(1)), Change::None);
        assert_eq!(c.producer(), Producer::Unheard);
        // The toggle bit (node guarding's) is not a state of its own.
        assert_eq!(
            c.on_heartbeat(18, 0x85, Tick(2)),
            Change::State(State::Operational)
        );
        assert_eq!(c.on_heartbeat(18, 0x05, Tick(3)), Change::None);
    }
}
