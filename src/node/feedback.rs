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

/// The ticks of requests an EBCU keeps, a ring by tick: longer than any feedback delay.
pub(super) const REQUESTS_KEPT: usize = 8;
const _: () = assert!(crate::node::config::FEEDBACK_DELAY_TICKS < REQUESTS_KEPT);

/// The ring slot of tick `k`.
pub(super) fn slot_of(k: u64) -> usize {
    (k % REQUESTS_KEPT as u64) as usize
}

/// Fills each motor car's capacity and the electric force to blend with at tick `k`, from the
/// requests `sent` (a ring by tick) `delay` ticks back.
pub(super) fn achieved(
    motors: &[MotorCar],
    sent: &[f64; REQUESTS_KEPT],
    (k, delay): (u64, usize),
    pneumatic_only: bool,
    b: &mut UnitBuffers,
) {
    // The request whose feedback arrives now, and the one the TCU is carrying out while this
    // tick's pneumatic command applies: when that one is lower (a neighbour failed, the
    // demand fell), the air must cover it now, not a loop delay later.
    let slot = |back: u64| slot_of(k.wrapping_sub(back));
    let asked = sent.get(slot(delay as u64)).copied().unwrap_or(0.0);
    let now_asked = if delay >= 2 {
        sent.get(slot(1)).copied().unwrap_or(0.0)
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
