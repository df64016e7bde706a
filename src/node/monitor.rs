//! The run as the frames tell it: a pure trace builder that is fed every frame on the bus and
//! rebuilds the per-car trace in the `simulate --csv` layout (one row a VehicleMotion frame from
//! the brake application on), the application and the standstill. It judges frames with the
//! roles' own receiver ([`Watched`]), so a forged or replayed frame does not enter the trace or
//! the report.

use super::liveness::Liveness;
use super::role::{NodeConfig, Received, Tick};
use super::watched::{Values, Watched};
use crate::model::Model;
use crate::model::curves::BrakeLevel;
use crate::model::trace;
use crate::wire::frame::{self, Frame};
use crate::wire::{MESSAGES, MessageDef, sig};
use std::sync::Arc;

/// What the trace takes from a message, found once by its family's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Command,
    Feedback,
    UnitCommand,
    Motion,
    Other,
}

impl Kind {
    fn of(m: &MessageDef) -> Self {
        match m.family() {
            "BrakeCommand" => Self::Command,
            "ElectricBrakeFeedback" => Self::Feedback,
            "UnitBrakeCommand" => Self::UnitCommand,
            "VehicleMotion" => Self::Motion,
            _ => Self::Other,
        }
    }
}

pub struct Monitor {
    model: Arc<Model>,
    /// Each message's kind, by its index in `MESSAGES`.
    kinds: Vec<Kind>,
    feb_kn: Vec<f64>,
    pbc_kpa: Vec<f64>,
    /// Each car's pneumatic force of the row being written, kN (kept: a row a tick).
    fab_kn: Vec<f64>,
    level: BrakeLevel,
    applied_at: Option<f64>,
    standstill_at: Option<(f64, f64)>,
    /// Node time of the standstill the train is at now, if it stands after a stop.
    resting_since: Option<f64>,
    last_v: f64,
    rows: Vec<Vec<f64>>,
    /// One receiver a message, by its index in `MESSAGES`.
    rx: Vec<Watched>,
    /// The ticks the bus carried frames in: a sender's silence is counted in them.
    live: Liveness,
    tick_s: f64,
    /// This tick's VehicleMotion, written as a row when the tick ends: a row is the motion
    /// with the brake states of its own tick, whichever order the senders' frames came in.
    motion: Option<(f64, Values)>,
}

impl Monitor {
    /// The monitor of a node of `cfg` (its model, tick and keys).
    pub fn new(cfg: &NodeConfig) -> Self {
        let model = cfg.model.clone();
        let cars = model.consist.cars();
        Self {
            feb_kn: vec![0.0; cars],
            pbc_kpa: vec![0.0; cars],
            fab_kn: vec![0.0; cars],
            level: BrakeLevel::Release,
            applied_at: None,
            standstill_at: None,
            resting_since: None,
            last_v: cfg.v0_kmh,
            rows: Vec::new(),
            rx: MESSAGES
                .iter()
                .map(|m| {
                    if m.tick_multiple == 1 {
                        Watched::new(m, cfg)
                    } else {
                        Watched::per_cycle(m, cfg)
                    }
                })
                .collect(),
            kinds: MESSAGES.iter().map(Kind::of).collect(),
            live: Liveness::new(cfg.window()),
            tick_s: cfg.tick_s,
            motion: None,
            model,
        }
    }

    /// Node time of the first BrakeCommand with a level (t = 0 of the trace), s.
    pub fn applied_at(&self) -> Option<f64> {
        self.applied_at
    }

    /// Node time and distance of the standstill.
    pub fn standstill_at(&self) -> Option<(f64, f64)> {
        self.standstill_at
    }

    /// Whether the run is over at node time `now`: the train has stood at its standstill (the
    /// latest, after a re-formation's second stop) for `hold_s`.
    pub fn held(&self, now: f64, hold_s: f64) -> bool {
        self.resting_since.is_some_and(|t| now >= t + hold_s)
    }

    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    pub fn into_rows(self) -> Vec<Vec<f64>> {
        self.rows
    }

    /// The IDs with foreign frames on the bus (not their senders'), in ID order.
    pub fn intrusions(&self) -> Vec<super::Intrusion> {
        MESSAGES
            .iter()
            .zip(&self.rx)
            // CiA 301's services are not authenticated: none of their frames is foreign.
            .filter(|(m, _)| !super::canopen::cob::is_service(m.id))
            .filter_map(|(m, w)| {
                let f = w.foreign();
                Some(super::Intrusion {
                    id: m.id,
                    message: m.name,
                    frames: f.frames,
                    since_s: f.first?.0 as f64 * self.tick_s,
                    last_s: f.last.0 as f64 * self.tick_s,
                })
            })
            .collect()
    }

    /// A frame seen on the bus at node time `t_s`; whether it entered the trace (the messages
    /// the trace does not take are judged for the intrusions only).
    pub fn on(&mut self, t_s: f64, f: &Frame) -> bool {
        // Stamped with the nearest tick: a sender's tick on the virtual bus, its arrival
        // (within the receivers' window) on SocketCAN.
        let at = Tick((t_s.max(0.0) / self.tick_s).round() as u64);
        if at > self.live.last() {
            self.settle();
            // The tick of a frame is alive: the bus carried it.
            self.live.tick(at);
        }
        let Some(i) = MessageDef::index_of(f.id) else {
            return false;
        };
        let rx = Received::at_tick(at, at, *f);
        let Some(w) = self.rx.get_mut(i) else {
            return false;
        };
        w.judge(&self.live);
        let Some(d) = w.accept(&rx) else {
            return false;
        };
        self.apply(i, at.0 as f64 * self.tick_s, d.v)
    }

    /// The end of the bus's last tick: its motion row is written. Call it once more after the
    /// last frame.
    pub fn settle(&mut self) {
        if let Some((t_s, v)) = self.motion.take() {
            self.on_motion(t_s, |k| v.at(k));
        }
    }

    /// A frame of `MESSAGES[i]` its receiver delivered enters the trace, if the trace takes
    /// its message; only the signals the trace takes are decoded.
    fn apply(&mut self, i: usize, t_s: f64, values: Values) -> bool {
        let kind = self.kinds.get(i).copied().unwrap_or(Kind::Other);
        let Some(msg) = MESSAGES.get(i).filter(|_| kind != Kind::Other) else {
            return false;
        };
        let index = |base: u32| (msg.id - base) as usize;
        let v = |k: usize| (k < msg.signals.len()).then(|| values.at(k));
        match kind {
            Kind::Command => {
                let Some(code) = v(sig::brake_command::LEVEL) else {
                    return true;
                };
                self.level = frame::level_from_code(code);
                if self.applied_at.is_none() && self.level != BrakeLevel::Release {
                    self.applied_at = Some(t_s);
                }
            }
            Kind::Feedback => {
                let force = v(sig::electric_brake_feedback::FORCE_ACHIEVED);
                if let (Some(x), Some(force)) = (
                    self.feb_kn
                        .get_mut(index(sig::electric_brake_feedback::FIRST_ID)),
                    force,
                ) {
                    *x = force;
                }
            }
            Kind::UnitCommand => {
                let u = index(sig::unit_brake_command::FIRST_ID);
                if let Some(unit) = self.model.consist.units().get(u) {
                    for (slot, car) in unit.cars().enumerate() {
                        if let (Some(p), Some(x)) = (
                            v(sig::unit_brake_command::PRESSURE_CAR1 + slot),
                            self.pbc_kpa.get_mut(car),
                        ) {
                            *x = p;
                        }
                    }
                }
            }
            Kind::Motion => self.motion = Some((t_s, values)),
            Kind::Other => {}
        }
        true
    }

    fn on_motion(&mut self, t: f64, v: impl Fn(usize) -> f64) {
        use sig::vehicle_motion as vm;
        let Some(t0) = self.applied_at else { return };
        // A train formed on the bus stops again after each re-formation: the run holds from
        // the latest standstill (`resting_since`); the trace and the report keep the first.
        let still =
            vm::Standstill::from_phys(v(vm::STANDSTILL)) == Some(vm::Standstill::Standstill);
        match (still, self.resting_since) {
            (true, None) if t > t0 => self.resting_since = Some(t),
            (false, Some(_)) => self.resting_since = None,
            _ => {}
        }
        if self.standstill_at.is_some() || t <= t0 {
            return;
        }
        let (speed, x, a_total) = (v(vm::SPEED), v(vm::DISTANCE), v(vm::DECELERATION));
        let m = &self.model;
        for (fab, p) in self.fab_kn.iter_mut().zip(&self.pbc_kpa) {
            *fab = m.cylinder.force_n(*p) / 1000.0;
        }
        let total: f64 = self.feb_kn.iter().chain(&self.fab_kn).sum::<f64>() * 1000.0;
        let train = [
            t - t0,
            speed,
            x,
            m.curves.target(self.level, self.last_v),
            total / m.total_mass_dyn_kg,
            a_total,
        ];
        let cars = self
            .feb_kn
            .iter()
            .zip(&self.fab_kn)
            .zip(&self.pbc_kpa)
            .map(|((feb, fab), pbc)| [*feb, *fab, *pbc]);
        let mut row = Vec::with_capacity(trace::TRAIN.len() + 3 * self.feb_kn.len());
        trace::write_row(&mut row, train, cars);
        self.rows.push(row);
        self.last_v = speed;
        if vm::Standstill::from_phys(v(vm::STANDSTILL)) == Some(vm::Standstill::Standstill) {
            self.standstill_at = Some((t, x));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_ends_when_the_standstill_has_been_held() {
        let model = crate::config::Params::default().model().unwrap();
        let mut m = Monitor::new(&NodeConfig::new(std::sync::Arc::new(model), 0.01, 120.0));
        assert!(
            !m.held(1e6, 0.5),
            "a train that never stopped holds nothing"
        );
        m.resting_since = Some(30.0);
        assert!(!m.held(30.49, 0.5));
        assert!(m.held(30.5, 0.5) && m.held(31.0, 0.5));
        assert!(m.held(30.0, 0.0), "no hold: the run ends at the standstill");
    }
}
