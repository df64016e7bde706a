//! The EBCU's view of one motor car's electric brake: the TCU's feedback as last delivered.

use super::{Link, Values, Watched};
use crate::model::unit::UnitBuffers;
use crate::wire::sig;

/// ElectricBrakeFeedback.ForceAchieved's resolution, N, and a hair for the rounding.
const FEEDBACK_LSB_N: f64 = sig::electric_brake_feedback::lsb::FORCE_ACHIEVED * 1000.0 + 1e-6;

pub(super) struct MotorCar {
    /// Index within the unit.
    pub(super) slot: usize,
    pub(super) fb: Watched,
    pub(super) achieved_n: f64,
    pub(super) capacity_n: f64,
    pub(super) link: Link,
}

impl MotorCar {
    pub(super) fn on_feedback(&mut self, v: &Values) {
        use sig::electric_brake_feedback as fb;
        let ok = fb::State::from_phys(v.at(fb::STATE)) != Some(fb::State::Fault);
        self.achieved_n = if ok {
            v.at(fb::FORCE_ACHIEVED) * 1000.0
        } else {
            0.0
        };
        self.capacity_n = if ok { v.at(fb::CAPACITY) * 1000.0 } else { 0.0 };
    }
}

/// The ticks of requests an EBCU keeps: longer than any feedback delay.
const REQUESTS_KEPT: usize = 8;
const _: () = assert!(crate::node::config::FEEDBACK_DELAY_TICKS < REQUESTS_KEPT);

/// The longest feedback delay the ring answers for, ticks.
pub(super) const LONGEST_DELAY: usize = REQUESTS_KEPT - 1;

/// The per-motor-car request sent at each of the last ticks, a ring by tick: every tick has
/// its slot, so a request looked up is always there (0 N before the first was sent).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Requests([f64; REQUESTS_KEPT]);

impl Requests {
    /// Tick `k`'s place in the ring: a remainder of its length, so the index below cannot fail.
    fn index_of(k: u64) -> usize {
        (k % REQUESTS_KEPT as u64) as usize
    }

    /// The request sent at tick `k` (within the last `REQUESTS_KEPT` ticks).
    pub(super) fn at(&self, k: u64) -> f64 {
        self.0[Self::index_of(k)]
    }

    pub(super) fn set(&mut self, k: u64, request_n: f64) {
        self.0[Self::index_of(k)] = request_n;
    }
}

/// Fills each motor car's capacity and the electric force to blend with at tick `k`, from the
/// requests `sent` (a ring by tick) `delay` ticks back.
pub(super) fn achieved(
    motors: &[MotorCar],
    sent: &Requests,
    (k, delay): (u64, usize),
    pneumatic_only: bool,
    b: &mut UnitBuffers,
) {
    // The request whose feedback arrives now, and the one the TCU is carrying out while this
    // tick's pneumatic command applies: when that one is lower (a neighbour failed, the
    // demand fell), the air must cover it now, not a loop delay later.
    let asked = sent.at(k.wrapping_sub(delay as u64));
    let now_asked = if delay >= 2 {
        sent.at(k.wrapping_sub(1))
    } else {
        f64::INFINITY
    };
    for c in b.capacity.iter_mut().chain(b.electric.iter_mut()) {
        *c = 0.0;
    }
    for m in motors {
        if let (Some(c), Some(e)) = (b.capacity.get_mut(m.slot), b.electric.get_mut(m.slot)) {
            *c = if pneumatic_only { 0.0 } else { m.capacity_n };
            // Pneumatic only: the air takes the whole demand now, not after the TCU has ramped down.
            *e = if pneumatic_only {
                0.0
            } else if (m.achieved_n - asked).abs() <= FEEDBACK_LSB_N {
                asked.min(now_asked)
            } else {
                m.achieved_n.min(now_asked)
            };
        }
    }
}
