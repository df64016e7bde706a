//! The traction converter of one motor car: gives the electric brake its unit's EBCU asks for,
//! up to its characteristic at the current speed (constant force, then constant power, faded out
//! at the changeover), through an optional first-order response, and feeds back what it achieved
//! and what it could give.

use super::formation::Place;
use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::{Cause, Heartbeat, Link, NodeState, Values, Watched, fault_bits, ids, sum_counts};
use crate::model::consist::CarKind;
use crate::model::dynamics::Lag;
use crate::model::traction::ElectricBrake;
use crate::wire::frame::{self, Frame};
use crate::wire::sig::electric_brake_feedback::State;
use crate::wire::{MessageDef, e2e, sig};

/// A request above the capacity by more than this, N, reports DERATED.
const DERATE_MARGIN_N: f64 = 1.0;

pub struct Tcu {
    core: RoleCore,
    electric: ElectricBrake,
    request_rx: Watched,
    motion: Watched,
    msg: &'static MessageDef,
    request_n: f64,
    v_kmh: f64,
    achieved: Lag,
    /// The converter fails (reports FAULT, gives nothing) from this tick on.
    fail_at: Option<Tick>,
    state: State,
}

impl Tcu {
    /// The TCU of car `car` (1-based), which must be a motor car, in the slot of its position.
    pub fn new(cfg: &NodeConfig, car: usize, fail_at_s: Option<f64>) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let places = super::formation::fixed(c);
        let place = c
            .unit_of(car.wrapping_sub(1))
            .and_then(|u| places.get(u))
            .copied();
        let place = place.ok_or_else(|| NodeError::NoSuchInstance {
            what: "motor car",
            index: car,
            consist: c.to_string(),
        })?;
        Self::placed(cfg, car, place, fail_at_s)
    }

    /// The TCU of the model's car `car` (1-based), a motor car of the unit at `place`.
    pub fn placed(
        cfg: &NodeConfig,
        car: usize,
        place: Place,
        fail_at_s: Option<f64>,
    ) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let unit = c
            .unit_of(car.wrapping_sub(1))
            .and_then(|u| c.units().get(u));
        let (Some(unit), Some(CarKind::Motor)) = (unit, c.kinds().get(car.wrapping_sub(1))) else {
            return Err(NodeError::NoSuchInstance {
                what: "motor car",
                index: car,
                consist: c.to_string(),
            });
        };
        let car = place.car(car - 1 - unit.first);
        let id = RoleId::Tcu(car);
        let hb = Heartbeat::new(ids::node_status(id), &format!("NodeStatus of {id}"), cfg)?;
        Ok(Self {
            core: RoleCore::new(id, Some(hb), cfg),
            electric: cfg.model.electric,
            request_rx: Watched::new(
                ids::message(ids::unit_command(place.slot), "UnitBrakeCommand")?,
                cfg,
            ),
            motion: Watched::new(
                ids::message(Some(sig::vehicle_motion::FIRST_ID), "VehicleMotion")?,
                cfg,
            ),
            msg: ids::message(
                ids::feedback(car),
                &format!("ElectricBrakeFeedback of car {car}"),
            )?,
            request_n: 0.0,
            v_kmh: cfg.v0_kmh,
            achieved: Lag::new(cfg.tick_s, cfg.tcu_time_constant_s),
            fail_at: fail_at_s.map(|t| cfg.tick_at(t)),
            state: State::Off,
        })
    }

    fn feedback(&mut self, capacity_n: f64) -> Frame {
        use sig::electric_brake_feedback as fb;
        let mut v = [0.0; fb::SIGNALS];
        v[fb::FORCE_ACHIEVED] = self.achieved.output() / 1000.0;
        v[fb::CAPACITY] = capacity_n / 1000.0;
        v[fb::STATE] = self.state.phys();
        frame::build(self.msg, &v, &mut self.core.tx)
    }

    /// The converter's state this tick, with the event of a change into FAULT or OFF.
    fn next_state(&mut self, k: Tick, failed: bool, link: Link, capacity: f64) {
        let new_state = if failed {
            State::Fault
        } else if link != Link::Fresh {
            // No request (yet, or lost for the timeout): the electric brake is off.
            State::Off
        } else if self.request_n > capacity + DERATE_MARGIN_N {
            State::Derated
        } else {
            State::Ok
        };
        if new_state == State::Fault && self.state != State::Fault {
            self.core.event(k, Cause::ConverterFault);
        } else if link == Link::Lost && new_state == State::Off && self.state != State::Off {
            self.core.event(k, Cause::RequestLost);
        }
        self.state = new_state;
    }
}

impl Tcu {
    fn on_request(&mut self, v: &Values) {
        self.request_n = v.at(sig::unit_brake_command::ELECTRIC_REQUEST).max(0.0) * 1000.0;
    }
}

impl Role for Tcu {
    role_core!();

    fn frame(&mut self, rx: &Received) -> bool {
        if let Some(d) = self.request_rx.accept(rx) {
            self.on_request(&d.v);
        } else if let Some(d) = self.motion.accept(rx) {
            self.v_kmh = d.v.at(sig::vehicle_motion::SPEED);
            let still =
                sig::vehicle_motion::Standstill::from_phys(d.v.at(sig::vehicle_motion::STANDSTILL))
                    == Some(sig::vehicle_motion::Standstill::Standstill);
            self.core.heard_motion(rx.at, !still);
        } else {
            return false;
        }
        true
    }

    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        let link = self.request_rx.judge(&self.core.live);
        let _ = self.motion.judge(&self.core.live);
        let failed = self.fail_at.is_some_and(|f| k >= f);
        let capacity = if failed {
            0.0
        } else {
            self.electric.capacity_n(self.v_kmh / 3.6)
        };
        self.next_state(k, failed, link, capacity);
        let target = match self.state {
            State::Ok | State::Derated => self.request_n.min(capacity),
            State::Fault | State::Off => 0.0,
        };
        // A failed converter gives nothing at once; a healthy one follows its response, over
        // every tick that passed.
        if failed {
            self.achieved.set(0.0);
        } else {
            for _ in 0..passed.ticks {
                self.achieved.step(target);
            }
        }
        let f = self.feedback(capacity);
        out(f);
        let (state, bits) = match self.state {
            State::Fault => (NodeState::Fault, 0),
            _ if link == Link::Lost => (NodeState::Degraded, fault_bits::REQUEST_LOST),
            _ => (NodeState::Operational, 0),
        };
        self.core.heartbeat(k, passed, state, bits, out);
    }

    fn safe_state(&mut self, out: &mut dyn FnMut(Frame)) {
        self.achieved.set(0.0);
        self.state = State::Off;
        let f = self.feedback(0.0);
        out(f);
        self.core.safe_heartbeat(0, out);
    }

    fn receivers(&self) -> Vec<&Watched> {
        vec![&self.request_rx, &self.motion]
    }

    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        vec![&mut self.request_rx, &mut self.motion]
    }

    fn e2e(&self) -> e2e::Counts {
        sum_counts([&self.request_rx, &self.motion])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::lockstep::Lockstep;
    use crate::node::lockstep::fixtures::{config, last, signed};
    use crate::wire::frame::TxCounters;
    use sig::electric_brake_feedback as fb;

    /// Puts on the bus the UnitBrakeCommand of unit 1 asking `kn` of each motor car, and
    /// VehicleMotion at `kmh`, signed as their senders sign them.
    fn inject(b: &mut Lockstep, tx: &mut TxCounters, kn: f64, kmh: f64) {
        for f in commands(tx, kn, kmh) {
            let f = signed(&config(), b, f);
            b.inject(f);
        }
    }

    fn commands(tx: &mut TxCounters, kn: f64, kmh: f64) -> [Frame; 2] {
        let unit = MessageDef::by_id(sig::unit_brake_command::IDS[0]).unwrap();
        let motion = MessageDef::by_id(sig::vehicle_motion::FIRST_ID).unwrap();
        let mut v = [0.0; 8];
        v[sig::unit_brake_command::ELECTRIC_REQUEST] = kn;
        let u = frame::build(unit, &v, tx);
        let mut v = [0.0; 8];
        v[sig::vehicle_motion::SPEED] = kmh;
        [u, frame::build(motion, &v, tx)]
    }

    fn tcu(fail_at_s: Option<f64>) -> Lockstep {
        let cfg = config();
        Lockstep::new(vec![Box::new(Tcu::new(&cfg, 2, fail_at_s).unwrap())])
    }

    #[test]
    fn it_gives_what_is_asked_up_to_its_characteristic_and_stops_when_the_request_is_lost() {
        let mut b = tcu(None);
        let mut tx = TxCounters::default();
        let feedback = sig::electric_brake_feedback::IDS[1];
        for kn in [50.0, 120.0] {
            for _ in 0..3 {
                inject(&mut b, &mut tx, kn, 300.0);
                b.step();
            }
            let v = last(&b, feedback).unwrap();
            // At 300 km/h the converter gives at most 7000 kW / 83.3 m/s = 84 kN.
            let want = f64::min(kn, 84.0);
            assert!((v[fb::FORCE_ACHIEVED] - want).abs() < 0.051, "{kn}: {v:?}");
            assert!((v[fb::CAPACITY] - 84.0).abs() < 0.051);
            let state = if kn > 84.0 { State::Derated } else { State::Ok };
            assert_eq!(v[fb::STATE], state.phys());
        }
        b.run(3);
        let v = last(&b, feedback).unwrap();
        assert_eq!(
            (v[fb::FORCE_ACHIEVED], v[fb::STATE]),
            (0.0, State::Off.phys())
        );
        let causes: Vec<Cause> = b.roles[0]
            .events()
            .iter()
            .map(|e| e.cause.clone())
            .collect();
        assert_eq!(causes, vec![Cause::RequestLost]);
    }

    #[test]
    fn a_failed_converter_reports_fault_and_gives_nothing_at_once() {
        let mut b = tcu(Some(0.05));
        let mut tx = TxCounters::default();
        for _ in 0..10 {
            inject(&mut b, &mut tx, 50.0, 100.0);
            b.step();
            let v = last(&b, sig::electric_brake_feedback::IDS[1]).unwrap();
            if b.tick().0 >= 5 {
                assert_eq!(
                    (v[fb::FORCE_ACHIEVED], v[fb::STATE]),
                    (0.0, State::Fault.phys())
                );
            } else if b.tick().0 >= 2 {
                assert_eq!(v[fb::FORCE_ACHIEVED], 50.0);
            }
        }
        let e = b.roles[0].events();
        assert_eq!(e.len(), 1);
        assert_eq!(
            (e[0].k, e[0].cause.clone()),
            (Tick(5), Cause::ConverterFault)
        );
    }

    #[test]
    fn a_receive_timeout_written_in_pre_operational_retimes_the_receivers_and_their_rpdos() {
        use crate::node::canopen::{cob, slave::Startup};
        let cfg = NodeConfig {
            nmt: Startup::Rig,
            ..config()
        };
        let mut t = Tcu::new(&cfg, 2, None).unwrap();
        crate::node::role::serve_rpdos(&mut t, &cfg);
        let deadlines =
            |t: &Tcu| -> Vec<u64> { t.receivers().iter().map(|w| w.deadline_ticks()).collect() };
        let before = deadlines(&t);
        assert!(before.iter().all(|d| *d >= 3), "{before:?}");
        let sdo = |t: &mut Tcu, req: [u8; 8], k: u64| {
            let f = Frame::from_parts(cob::sdo_rx(33), &req).unwrap();
            t.on_frame(&Received::at_tick(Tick(k), Tick(k), f));
            let mut resp = None;
            t.on_tick(Tick(k), &mut |f| {
                if f.id == cob::sdo_tx(33) {
                    resp = Some(<[u8; 8]>::try_from(f.payload()).unwrap());
                }
            });
            resp.unwrap()
        };
        // Past the run's --timeout-ticks (3): too high; 0: too low; 1: written.
        let r = sdo(&mut t, [0x23, 0x00, 0x30, 2, 4, 0, 0, 0], 1);
        assert_eq!(
            (r[0], u32::from_le_bytes(r[4..].try_into().unwrap())),
            (0x80, 0x0609_0031)
        );
        let r = sdo(&mut t, [0x23, 0x00, 0x30, 2, 0, 0, 0, 0], 2);
        assert_eq!(u32::from_le_bytes(r[4..].try_into().unwrap()), 0x0609_0032);
        assert_eq!(deadlines(&t), before, "a refused write changes nothing");
        assert_eq!(sdo(&mut t, [0x23, 0x00, 0x30, 2, 1, 0, 0, 0], 3)[0], 0x60);
        let after = deadlines(&t);
        let cycles: Vec<u64> = before.iter().map(|d| d / 3).collect();
        assert_eq!(after, cycles, "one cycle of each message");
        let r = sdo(&mut t, [0x40, 0x00, 0x14, 5, 0, 0, 0, 0], 4);
        let ms = u16::from_le_bytes([r[4], r[5]]);
        assert_eq!(
            u64::from(ms),
            after[0] * 10,
            "the first RPDO's deadline, ms"
        );
    }
}
