//! The run as the frames tell it: a pure trace builder that is fed every frame on the bus and
//! rebuilds the per-car trace in the `simulate --csv` layout (one row a VehicleMotion frame from
//! the brake application on), the application and the standstill. It judges frames with the same
//! E2E receivers as the roles, so a forged or replayed frame does not enter the trace.

use super::role::DEFAULT_MAX_LOST;
use crate::model::Model;
use crate::model::curves::BrakeLevel;
use crate::model::trace;
use crate::wire::frame::{self, Frame};
use crate::wire::{MESSAGES, MessageDef, e2e, sig};
use std::sync::Arc;

pub struct Monitor {
    model: Arc<Model>,
    feb_kn: Vec<f64>,
    pbc_kpa: Vec<f64>,
    level: BrakeLevel,
    applied_at: Option<f64>,
    standstill_at: Option<(f64, f64)>,
    last_v: f64,
    rows: Vec<Vec<f64>>,
    /// One receiver a protected message, by its index in `MESSAGES`.
    rx: Vec<Option<e2e::Receiver>>,
}

impl Monitor {
    pub fn new(model: Arc<Model>, v0_kmh: f64) -> Self {
        let cars = model.consist.cars();
        Self {
            feb_kn: vec![0.0; cars],
            pbc_kpa: vec![0.0; cars],
            level: BrakeLevel::Release,
            applied_at: None,
            standstill_at: None,
            last_v: v0_kmh,
            rows: Vec::new(),
            rx: MESSAGES
                .iter()
                .map(|m| {
                    m.e2e_data_id
                        .map(|id| e2e::Receiver::new(id, DEFAULT_MAX_LOST))
                })
                .collect(),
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

    /// The frame's values, if it is a message of the DBC that passes its E2E check.
    fn values(&mut self, f: &Frame) -> Option<(&'static MessageDef, [f64; 8])> {
        let i = MESSAGES.iter().position(|m| m.id == f.id)?;
        let msg = MESSAGES.get(i)?;
        if let Some(Some(rx)) = self.rx.get_mut(i)
            && !rx.on_frame(f.payload()).accept
        {
            return None;
        }
        Some((msg, frame::values(msg, f)?))
    }

    /// A frame seen on the bus at node time `t_s`.
    pub fn on(&mut self, t_s: f64, f: &Frame) {
        let Some((msg, v)) = self.values(f) else {
            return;
        };
        let index = |base: u32| (f.id - base) as usize;
        match msg.family() {
            "BrakeCommand" => {
                self.level = frame::level_from_code(v[sig::brake_command::LEVEL]);
                if self.applied_at.is_none() && self.level != BrakeLevel::Release {
                    self.applied_at = Some(t_s);
                }
            }
            "ElectricBrakeFeedback" => {
                if let Some(x) = self
                    .feb_kn
                    .get_mut(index(sig::electric_brake_feedback::FIRST_ID))
                {
                    *x = v[sig::electric_brake_feedback::FORCE_ACHIEVED];
                }
            }
            "UnitBrakeCommand" => {
                let u = index(sig::unit_brake_command::FIRST_ID);
                if let Some(unit) = self.model.consist.units().get(u) {
                    for (slot, car) in unit.cars().enumerate() {
                        if let (Some(p), Some(x)) = (
                            v.get(sig::unit_brake_command::PRESSURE_CAR1 + slot),
                            self.pbc_kpa.get_mut(car),
                        ) {
                            *x = *p;
                        }
                    }
                }
            }
            "VehicleMotion" => self.on_motion(t_s, &v),
            _ => {}
        }
    }

    fn on_motion(&mut self, t: f64, v: &[f64; 8]) {
        use sig::vehicle_motion as vm;
        let Some(t0) = self.applied_at else { return };
        if self.standstill_at.is_some() || t <= t0 {
            return;
        }
        let (speed, x, a_total) = (v[vm::SPEED], v[vm::DISTANCE], v[vm::DECELERATION]);
        let m = &self.model;
        let fab: Vec<f64> = self
            .pbc_kpa
            .iter()
            .map(|p| m.cylinder.force_n(*p) / 1000.0)
            .collect();
        let total: f64 = self.feb_kn.iter().chain(&fab).sum::<f64>() * 1000.0;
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
            .zip(&fab)
            .zip(&self.pbc_kpa)
            .map(|((feb, fab), pbc)| [*feb, *fab, *pbc]);
        let mut row = Vec::with_capacity(trace::TRAIN.len() + 3 * self.feb_kn.len());
        trace::write_row(&mut row, train, cars);
        self.rows.push(row);
        self.last_v = speed;
        if vm::Standstill::from_phys(v[vm::STANDSTILL]) == Some(vm::Standstill::Standstill) {
            self.standstill_at = Some((t, x));
        }
    }
}
