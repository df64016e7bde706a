//! The driving contract, in one place for the shell's tasks and for `lockstep`: how a bus's
//! frames and a tick reach a role.
//!
//! - **Stamping.** A frame is stamped with a tick from its bus time: on the virtual clock the
//!   nearest tick (a frame carries its sender's tick time); on the real clock the tick its time
//!   falls in (on SocketCAN its arrival; on the virtual bus its sender's tick time, which falls
//!   in that tick). Never after the tick being handled.
//! - **Batching.** At tick k the role is handed, in bus order, every frame stamped before k. A
//!   frame stamped at k (sent in it, on the virtual bus; arrived since its start, on SocketCAN)
//!   waits for the next tick, so that the outcome does not depend on which of two tasks woken
//!   at one instant ran first.
//! - **Delivery.** Then a bus-off the controller saw is the role's to report, and the role
//!   steps over tick k (a late tick catches up, `Role::on_tick`); what it sends goes to the bus.
//!
//! The bus is an [`Inlet`]: frames in bus order, each with a token the bus gives back for the
//! frames the role acted on (the virtual bus's tap counts injections acted on from them).

use super::role::{Received, Role, Tick};
use crate::wire::frame::Frame;

/// How a frame's bus time becomes a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamping {
    tick_us: u64,
    /// The nearest tick (the virtual bus), or the tick it falls in (arrival on SocketCAN).
    nearest: bool,
}

impl Stamping {
    /// The virtual clock (and lockstep): a frame carries its sender's tick time.
    pub fn sender_ticks(tick_us: u64) -> Self {
        Self {
            tick_us: tick_us.max(1),
            nearest: true,
        }
    }

    /// The real clock: a frame's time is its arrival (SocketCAN), or its sender's tick time.
    pub fn arrival(tick_us: u64) -> Self {
        Self {
            tick_us: tick_us.max(1),
            nearest: false,
        }
    }

    /// The tick of bus time `us`.
    pub fn at(&self, us: u64) -> Tick {
        let half = if self.nearest { self.tick_us / 2 } else { 0 };
        Tick(us.saturating_add(half) / self.tick_us)
    }
}

/// A bus as a role's task reads it: frames in bus order.
pub trait Inlet {
    /// What the bus knows of a frame and wants back if it is acted on.
    type Token: Copy;
    /// The next frame waiting: its bus time, µs, the frame and its token.
    fn next(&mut self) -> Option<(u64, Frame, Self::Token)>;
    /// The role acted on the frame of `token` (a receiver delivered it).
    fn acted(&mut self, _token: Self::Token) {}
    /// Whether the controller went bus-off since the last look (an error frame).
    fn bus_off(&mut self) -> bool {
        false
    }
}

/// One role's side of the contract: the frame that came too early for the tick handled.
#[derive(Debug, Clone)]
pub struct Handover<T> {
    stamping: Stamping,
    pending: Option<(Tick, Frame, T)>,
}

impl<T: Copy> Handover<T> {
    pub fn new(stamping: Stamping) -> Self {
        Self {
            stamping,
            pending: None,
        }
    }

    /// Hands `role` the frames stamped before tick `k`, in bus order; the first one stamped
    /// at `k` or later waits, with everything after it, for a later tick.
    fn receive<I: Inlet<Token = T>>(&mut self, role: &mut dyn Role, k: Tick, bus: &mut I) {
        loop {
            let (at, frame, token) = match self.pending.take() {
                Some(p) => p,
                None => match bus.next() {
                    Some((us, f, t)) => (self.stamping.at(us), f, t),
                    None => return,
                },
            };
            if at >= k {
                self.pending = Some((at, frame, token));
                return;
            }
            if role.on_frame(&Received::at_tick(k, at, frame)) {
                bus.acted(token);
            }
        }
    }

    /// The tick: the frames before it, a bus-off the controller saw, then the role's step, its
    /// frames to `out`.
    pub fn tick<I: Inlet<Token = T>>(
        &mut self,
        role: &mut dyn Role,
        k: Tick,
        bus: &mut I,
        out: &mut dyn FnMut(Frame),
    ) {
        self.receive(role, k, bus);
        if bus.bus_off() {
            role.on_bus_off(k);
        }
        role.on_tick(k, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_virtual_bus_stamps_the_nearest_tick_socketcan_the_tick_of_arrival() {
        let v = Stamping::sender_ticks(10_000);
        let a = Stamping::arrival(10_000);
        assert_eq!(v.at(29_999), Tick(3));
        assert_eq!(v.at(24_999), Tick(2));
        assert_eq!(a.at(29_999), Tick(2));
        assert_eq!(a.at(30_000), Tick(3));
        assert_eq!(a.at(u64::MAX), Tick(u64::MAX / 10_000), "no overflow");
    }
}
