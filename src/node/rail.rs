//! The rail's adhesion on the bus, only while the run models it (issue 14). The vehicle is the
//! wheels and the rail: it limits what each car's brake can put on the rail (a car asked for
//! more than μ·m·g·s slides, and its WSP gets η of it) and sends each unit's limits and slides
//! in RailAdhesion. The EBCU blends within the limits it last heard, with the core's
//! `limit_unit`, as `simulate` does: a sliding car's electric request drops to what it can
//! take, the air of the cars with adhesion to spare takes over, and CarBrakeStatus says which
//! cars its WSP holds.

use super::heartbeat::Cadence;
use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Tick};
use super::{Values, Watched, ids};
use crate::model::adhesion::{Adhesion, Limited, limit_unit};
use crate::model::blending;
use crate::model::consist::{CarKind, Consist};
use crate::model::cylinder::PressureLaw;
use crate::model::unit::UnitBuffers;
use crate::wire::frame::{self, Frame, TxCounters};
use crate::wire::{MessageDef, sig};

/// The vehicle's side: the true limits, and the slides since the last frame.
pub(super) struct RailOut {
    adhesion: Adhesion,
    msgs: Vec<&'static MessageDef>,
    units: Vec<std::ops::Range<usize>>,
    mu: Vec<f64>,
    limit_n: Vec<f64>,
    slid: Vec<bool>,
    /// How far over its limit a car's force may read and still be at it, N.
    slack_n: f64,
}

impl RailOut {
    pub(super) fn new(
        adhesion: Adhesion,
        consist: &Consist,
        law: &PressureLaw,
        msgs: Vec<&'static MessageDef>,
    ) -> Self {
        let n = consist.cars();
        // A force blended to the limit comes back through the wire's resolutions: a pressure
        // to 1 kPa, the electric force to 0.1 kN, the limit itself to 0.2 kN. Within them it is
        // the limit, not a slide.
        let n_per_kpa = if law.kpa_per_n > 0.0 {
            1.0 / law.kpa_per_n
        } else {
            0.0
        };
        Self {
            slack_n: n_per_kpa + 200.0,
            adhesion,
            msgs,
            units: consist.units().iter().map(|u| u.cars()).collect(),
            mu: vec![0.0; n],
            limit_n: vec![0.0; n],
            slid: vec![false; n],
        }
    }

    /// What the rail takes of each car's force at this speed and place: a car asked for more
    /// than its limit slides and gets η of the limit (its electric force first).
    pub(super) fn take(
        &mut self,
        v_kmh: f64,
        head_m: f64,
        electric: &mut [f64],
        pneumatic: &mut [f64],
    ) {
        self.adhesion
            .limits(v_kmh, head_m, &mut self.mu, &mut self.limit_n);
        let eta = self.adhesion.wsp_efficiency;
        let slack = self.slack_n;
        let cars = self.limit_n.iter().zip(self.slid.iter_mut());
        for ((e, p), (l, slid)) in electric.iter_mut().zip(pneumatic.iter_mut()).zip(cars) {
            if *e + *p > l + slack {
                *slid = true;
                let got = eta * l;
                *e = e.min(got);
                *p = got - *e;
            }
        }
    }

    /// Each unit's RailAdhesion at the DBC's cycle, at a tick of `tick_us`.
    pub(super) fn send(
        &mut self,
        (k, tick_us): (Tick, u64),
        passed: Passed,
        tx: &mut TxCounters,
        out: &mut dyn FnMut(Frame),
    ) {
        use sig::rail_adhesion as ra;
        for (msg, r) in self.msgs.iter().zip(&self.units) {
            if !Cadence::of(msg, tick_us).due(k, passed) {
                continue;
            }
            let mut v = [0.0; ra::SIGNALS];
            let mut slides = 0u8;
            let limits = self.limit_n.get(r.clone()).unwrap_or_default();
            let slid = self.slid.get(r.clone()).unwrap_or_default();
            let fields = v
                .get_mut(ra::LIMIT_CAR1..ra::LIMIT_CAR1 + 4)
                .unwrap_or_default();
            for (slot, ((x, limit), slid)) in fields.iter_mut().zip(limits).zip(slid).enumerate() {
                *x = limit / 1000.0;
                slides |= u8::from(*slid) << slot;
            }
            v[ra::SLIDES] = f64::from(slides);
            out(frame::build(msg, &v, tx));
        }
        self.slid.iter_mut().for_each(|s| *s = false);
    }
}

/// The EBCU's side: the limits its vehicle last sent, and what its WSP holds.
pub(super) struct RailIn {
    pub(super) rx: Watched,
    limit_n: [f64; 4],
    known: bool,
    /// The cars whose force the blend holds at their limit (CarBrakeStatus.Slide).
    pub(super) held: [bool; 4],
    efficiency: f64,
}

impl RailIn {
    /// Unit `unit`'s (1-based), when the run models adhesion.
    pub(super) fn for_unit(cfg: &NodeConfig, unit: usize) -> Result<Option<Self>, NodeError> {
        let Some(a) = &cfg.model.adhesion else {
            return Ok(None);
        };
        let msg = ids::message(ids::rail_adhesion(unit), "RailAdhesion")?;
        Ok(Some(Self::new(Watched::new(msg, cfg), a.wsp_efficiency)))
    }

    fn new(rx: Watched, efficiency: f64) -> Self {
        Self {
            rx,
            limit_n: [f64::INFINITY; 4],
            known: false,
            held: [false; 4],
            efficiency,
        }
    }

    pub(super) fn on_frame(&mut self, v: &Values) {
        use sig::rail_adhesion as ra;
        for (slot, l) in self.limit_n.iter_mut().enumerate() {
            *l = v.at(ra::LIMIT_CAR1 + slot) * 1000.0;
        }
        self.known = true;
    }

    /// Eqns 6-9 under the limits (`limit_unit`), the pressures for the air left; returns what
    /// each motor car may be asked for electrically (the least a held motor car can take).
    pub(super) fn apply(
        &mut self,
        kinds: &[CarKind],
        b: &mut UnitBuffers,
        law: &PressureLaw,
        braking: bool,
    ) -> f64 {
        if !self.known {
            return f64::INFINITY;
        }
        // A motor car held last tick had its request cut to what it can take: blend it with
        // what it is asked for, as `simulate` does, so that it is held again and the air of
        // eqn 9 is not handed to cars that cannot take it either.
        let mut rebalance = false;
        let held_motors = kinds.iter().zip(&self.held).enumerate();
        for (j, _) in held_motors.filter(|(_, (k, h))| **k == CarKind::Motor && **h) {
            if let (Some(e), Some(q), Some(c)) =
                (b.electric.get_mut(j), b.request.get(j), b.capacity.get(j))
            {
                *e = q.min(*c);
                rebalance = true;
            }
        }
        if rebalance {
            blending::pneumatic(kinds, &b.demand, &b.electric, &mut b.pneumatic);
        }
        let n = kinds.len().min(4);
        let (Some(limit_n), Some(electric), Some(pneumatic), Some(held)) = (
            self.limit_n.get(..n),
            b.electric.get_mut(..n),
            b.pneumatic.get_mut(..n),
            self.held.get_mut(..n),
        ) else {
            return f64::INFINITY;
        };
        let f = Limited {
            kinds,
            limit_n,
            electric,
            pneumatic,
            slide: held,
        };
        limit_unit(f, self.efficiency);
        for (p, fab) in b.pressure.iter_mut().zip(b.pneumatic.iter()) {
            *p = law.at(*fab, braking);
        }
        kinds
            .iter()
            .zip(&self.held)
            .zip(&self.limit_n)
            .filter(|((k, h), _)| **k == CarKind::Motor && **h)
            .map(|(_, l)| self.efficiency * l)
            .fold(f64::INFINITY, f64::min)
    }
}
