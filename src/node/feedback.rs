//! The EBCU's view of one motor car's electric brake: the TCU's feedback as last delivered.

use super::{Link, Watched};
use crate::wire::sig;

pub(super) struct MotorCar {
    /// Index within the unit.
    pub(super) slot: usize,
    pub(super) fb: Watched,
    pub(super) achieved_n: f64,
    pub(super) capacity_n: f64,
    pub(super) link: Link,
}

impl MotorCar {
    pub(super) fn on_feedback(&mut self, v: &[f64; 8]) {
        use sig::electric_brake_feedback as fb;
        let ok = fb::State::from_phys(v[fb::STATE]) != Some(fb::State::Fault);
        self.achieved_n = if ok {
            v[fb::FORCE_ACHIEVED] * 1000.0
        } else {
            0.0
        };
        self.capacity_n = if ok { v[fb::CAPACITY] * 1000.0 } else { 0.0 };
    }
}
