//! The run as the frames tell it: a pure trace builder that is fed every frame on the bus and
//! rebuilds the per-car trace in the `simulate --csv` layout (one row a VehicleMotion frame from
//! the brake application on), the application and the standstill. It judges frames with the same
//! guards as the roles, so a forged or replayed frame does not enter the trace or the report.

use super::role::{DEFAULT_MAX_LOST, DEFAULT_TIMEOUT_TICKS};
use crate::model::Model;
use crate::model::curves::BrakeLevel;
use crate::model::trace;
use crate::wire::frame::{self, Frame};
use crate::wire::guard::Guard;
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
    last_v: f64,
    rows: Vec<Vec<f64>>,
    /// One guard a protected message, by its index in `MESSAGES` (stamps in µs), with its
    /// cycle and when its sender was last heard, µs.
    rx: Vec<Option<(Guard, u64, Option<u64>)>>,
    /// Bus time in which the bus carried frames, µs: each gap between two frames counts for a
    /// tick at most, so that a monitor that stalled does not take its own lateness for the
    /// senders' silence (the roles' `Liveness`, in bus time).
    alive_us: u64,
    last_us: Option<u64>,
    tick_us: u64,
    /// The guards that hold a calm frame to the end of its tick, in the order the frames came:
    /// they are acted on, in that order, when a frame of a later tick comes (or at the end).
    settling: Vec<usize>,
}

impl Monitor {
    /// The monitor of a node that runs at a tick of `tick_s`.
    pub fn new(model: Arc<Model>, v0_kmh: f64, tick_s: f64) -> Self {
        let cars = model.consist.cars();
        Self {
            feb_kn: vec![0.0; cars],
            pbc_kpa: vec![0.0; cars],
            fab_kn: vec![0.0; cars],
            level: BrakeLevel::Release,
            applied_at: None,
            standstill_at: None,
            last_v: v0_kmh,
            rows: Vec::new(),
            rx: MESSAGES
                .iter()
                .map(|m| {
                    let cycle_us = (m.cycle_at(tick_s * 1e3) * 1e3).round() as u64;
                    m.e2e_data_id.map(|id| {
                        (
                            Guard::new(id, DEFAULT_MAX_LOST, cycle_us),
                            cycle_us.max(1),
                            None,
                        )
                    })
                })
                .collect(),
            kinds: MESSAGES.iter().map(Kind::of).collect(),
            alive_us: 0,
            last_us: None,
            tick_us: ((tick_s * 1e6).round() as u64).max(1),
            settling: Vec::with_capacity(MESSAGES.len()),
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

    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    pub fn into_rows(self) -> Vec<Vec<f64>> {
        self.rows
    }

    /// The IDs with foreign frames on the bus (bad CRC, implausible, conflicting), in ID order.
    pub fn intrusions(&self) -> Vec<super::Intrusion> {
        MESSAGES
            .iter()
            .zip(&self.rx)
            .filter_map(|(m, g)| {
                let f = g.as_ref()?.0.foreign();
                Some(super::Intrusion {
                    id: m.id,
                    message: m.name,
                    frames: f.frames,
                    since_s: f.first? as f64 / 1e6,
                    last_s: f.last as f64 / 1e6,
                })
            })
            .collect()
    }

    /// Forged frames that entered the trace (the bus's knowledge); must stay zero. The guards
    /// count them: a forged copy taken before the genuine frame, byte for byte the same, is
    /// not one (the trace holds what the sender sent).
    pub fn forged_acted(&self) -> u64 {
        self.rx
            .iter()
            .flatten()
            .map(|(g, _, _)| g.forged_acted())
            .sum()
    }

    /// The frame to act on now, its time and its values: a message of the DBC that its guard
    /// passes (while contested, the frame this one confirms).
    fn values(&mut self, t_us: u64, f: &Frame, forged: bool) -> Option<(usize, u64, Frame)> {
        let gap = self.last_us.map_or(0, |l| t_us.saturating_sub(l));
        self.alive_us += gap.min(self.tick_us);
        self.last_us = Some(t_us);
        let alive = self.alive_us;
        let i = MessageDef::index_of(f.id)?;
        let msg = MESSAGES.get(i)?;
        let (at, f) = match self.rx.get_mut(i) {
            Some(Some((g, cycle, heard))) => {
                // The roles' timeout rule: a sender silent (while the bus was alive) for more
                // than the default timeout must come back with a counter that moved on.
                let silent = heard.map(|h| alive.saturating_sub(h) / *cycle);
                g.set_silent(silent.is_some_and(|s| s > u64::from(DEFAULT_TIMEOUT_TICKS)));
                let before = g.in_line();
                let h = g.on_frame(msg, f, forged, t_us, true);
                if g.in_line() > before {
                    *heard = Some(alive);
                }
                if g.settling() && !self.settling.contains(&i) {
                    self.settling.push(i);
                }
                let h = h?;
                (h.at, h.frame)
            }
            _ => (t_us, *f),
        };
        Some((i, at, f))
    }

    /// A frame seen on the bus at node time `t_s`; `forged`: the bus knows it was injected.
    pub fn on(&mut self, t_s: f64, f: &Frame, forged: bool) {
        let t_us = crate::wire::us_of(t_s);
        // A frame of a later tick ends the last one (on SocketCAN the stamps are arrival times,
        // so a tick's frames differ by µs).
        if self
            .last_us
            .is_some_and(|l| t_us / self.tick_us > l / self.tick_us)
        {
            self.settle();
        }
        if let Some((i, at, f)) = self.values(t_us, f, forged) {
            self.apply(i, at as f64 / 1e6, &f);
        }
    }

    /// The end of the bus's last tick: the calm frames that no twin undid enter the trace, in
    /// the order they came. Call it once more after the last frame.
    pub fn settle(&mut self) {
        let mut settling = std::mem::take(&mut self.settling);
        // A row is the motion with the brake states of its own tick, whichever order the
        // senders' frames came in (on the bus it is the tasks', or the ECUs', order).
        let motion = |i: &usize| {
            MESSAGES
                .get(*i)
                .is_some_and(|m| m.id == sig::vehicle_motion::FIRST_ID)
        };
        let last = settling.iter().position(motion);
        if let Some(at) = last {
            let i = settling.remove(at);
            settling.push(i);
        }
        for &i in &settling {
            while let Some(h) = self.rx.get_mut(i).and_then(|g| g.as_mut()?.0.settle()) {
                self.apply(i, h.at as f64 / 1e6, &h.frame);
            }
        }
        settling.clear();
        self.settling = settling;
    }

    /// A frame of `MESSAGES[i]` enters the trace; only the signals the trace takes are decoded
    /// (a frame of the DBC's length: one of another is no frame of the message).
    fn apply(&mut self, i: usize, t_s: f64, f: &Frame) {
        let index = |base: u32| (f.id - base) as usize;
        let kind = self.kinds.get(i).copied().unwrap_or(Kind::Other);
        let Some(msg) = MESSAGES.get(i).filter(|m| kind != Kind::Other && m.fits(f)) else {
            return;
        };
        let w = crate::wire::codec::word(f.payload());
        let v = |k: usize| {
            msg.signals
                .get(k)
                .map(|s| crate::wire::codec::phys_in(w, s))
        };
        match kind {
            Kind::Command => {
                let Some(code) = v(sig::brake_command::LEVEL) else {
                    return;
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
            Kind::Motion => self.on_motion(t_s, |k| v(k).unwrap_or(0.0)),
            Kind::Other => {}
        }
    }

    fn on_motion(&mut self, t: f64, v: impl Fn(usize) -> f64) {
        use sig::vehicle_motion as vm;
        let Some(t0) = self.applied_at else { return };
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
