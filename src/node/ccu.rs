//! The central control unit: turns the driver's command into the train-level BrakeCommand every
//! tick, latches EB until standstill and a release, and watches every node's heartbeat.

use super::{
    CCU_NODE, Heartbeat, Link, NodeConfig, NodeError, NodeState, Role, RoleReport, VEHICLE_NODE,
    Watched, ebcu_node, fault_bits, message, node_status_id, sum_counts, tcu_node,
};
use crate::consist::CarKind;
use crate::curves::BrakeLevel;
use crate::protocol::frame::{self, Frame, TxCounters};
use crate::protocol::{MessageDef, sig};

/// Why EB is latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Latch {
    Handle,
    LoopOpen,
    DriverLost,
}

struct Watch {
    name: String,
    rx: Watched,
    last_s: Option<f64>,
    missing: bool,
    faulty: bool,
}

pub struct Ccu {
    cmd_msg: &'static MessageDef,
    driver: Watched,
    motion: Watched,
    nodes: Vec<Watch>,
    handle: BrakeLevel,
    loop_closed: bool,
    driver_ok: bool,
    standstill: bool,
    latched: Option<Latch>,
    tx: TxCounters,
    hb: Heartbeat,
    events: Vec<String>,
    /// Heartbeats are only judged after this, s.
    grace_s: f64,
    driver_seen: bool,
}

impl Ccu {
    pub fn new(cfg: &NodeConfig) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let mut expected = vec![(VEHICLE_NODE, "vehicle".to_string())];
        for u in 1..=c.units().len() {
            expected.push((ebcu_node(u), format!("EBCU{u:02}")));
        }
        for (i, k) in c.kinds().iter().enumerate() {
            if *k == CarKind::Motor {
                expected.push((tcu_node(i + 1), format!("TCU{:02}", i + 1)));
            }
        }
        let nodes = expected
            .into_iter()
            .map(|(node, name)| {
                Ok(Watch {
                    rx: Watched::per_cycle(message(node_status_id(node), &name)?, cfg),
                    name,
                    last_s: None,
                    missing: false,
                    faulty: false,
                })
            })
            .collect::<Result<Vec<_>, NodeError>>()?;
        let driver_msg = message(sig::driver_command::FIRST_ID, "DriverCommand")?;
        Ok(Self {
            cmd_msg: message(sig::brake_command::FIRST_ID, "BrakeCommand")?,
            // The desk sends at its own cycle: its timeout counts its cycles, not ticks.
            driver: Watched::per_cycle(driver_msg, cfg),
            motion: Watched::new(
                message(sig::vehicle_motion::FIRST_ID, "VehicleMotion")?,
                cfg,
            ),
            nodes,
            handle: BrakeLevel::Release,
            loop_closed: true,
            driver_ok: false,
            standstill: false,
            latched: None,
            tx: TxCounters::default(),
            hb: Heartbeat::new(CCU_NODE)?,
            events: Vec::new(),
            grace_s: 0.5,
            driver_seen: false,
        })
    }

    /// The level in force.
    pub fn level(&self) -> BrakeLevel {
        if self.latched.is_some() {
            BrakeLevel::Emergency
        } else {
            self.handle
        }
    }

    fn missing_any(&self) -> bool {
        self.nodes.iter().any(|n| n.missing || n.faulty)
    }
}

impl Role for Ccu {
    fn name(&self) -> &str {
        "CCU"
    }

    fn on_frame(&mut self, t: f64, f: &Frame) {
        if let Some(v) = self.driver.accept(f) {
            use sig::driver_command as dc;
            self.handle = frame::level_from_code(v[dc::BRAKE_HANDLE]);
            self.loop_closed = v[dc::EMERGENCY_LOOP] > 0.5;
            self.driver_seen = true;
            self.driver_ok = true;
        } else if let Some(v) = self.motion.accept(f) {
            self.standstill = v[sig::vehicle_motion::STANDSTILL] > 0.5;
        } else if let Some(n) = self.nodes.iter_mut().find(|n| n.rx.msg.id == f.id)
            && let Some(v) = n.rx.accept(f)
        {
            n.last_s = Some(t);
            let state = v[sig::node_status::STATE].round() as u8;
            let faulty = state == NodeState::Fault as u8;
            if faulty != n.faulty {
                self.events.push(format!(
                    "t={t:.2} s: node {} {}",
                    n.name,
                    if faulty { "reports FAULT" } else { "recovered" }
                ));
                n.faulty = faulty;
            }
        }
    }

    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame)) {
        if self.driver.on_tick() == Link::Lost && self.driver_ok {
            self.driver_ok = false;
            self.events.push(format!("t={t:.2} s: DriverCommand lost"));
        }
        self.motion.on_tick();
        for n in &mut self.nodes {
            let _ = n.rx.on_tick();
            let missing = t > self.grace_s && n.last_s.is_none_or(|s| t - s > 0.35);
            if missing != n.missing {
                self.events.push(format!(
                    "t={t:.2} s: node {} {}",
                    n.name,
                    if missing { "missing" } else { "back" }
                ));
                n.missing = missing;
            }
        }
        let cause = if self.driver_seen && !self.driver_ok {
            Some(Latch::DriverLost)
        } else if !self.loop_closed {
            Some(Latch::LoopOpen)
        } else if self.handle == BrakeLevel::Emergency {
            Some(Latch::Handle)
        } else {
            None
        };
        match (self.latched, cause) {
            (None, Some(c)) => {
                self.latched = Some(c);
                self.events.push(format!("t={t:.2} s: EB latched ({c:?})"));
            }
            (Some(_), None) if self.standstill && self.handle == BrakeLevel::Release => {
                self.latched = None;
                self.events
                    .push(format!("t={t:.2} s: EB released at standstill"));
            }
            _ => {}
        }
        use sig::brake_command as bc;
        let mut v = [0.0; bc::SIGNALS];
        v[bc::LEVEL] = frame::level_code(self.level());
        v[bc::EB_LATCHED] = if self.latched.is_some() { 1.0 } else { 0.0 };
        v[bc::MODE] = if self.latched.is_some() {
            2.0
        } else if self.missing_any() {
            1.0
        } else {
            0.0
        };
        out(frame::build(self.cmd_msg, &v, &mut self.tx));
        let (state, bits) = if self.missing_any() {
            (NodeState::Degraded, fault_bits::NODE_MISSING)
        } else {
            (NodeState::Operational, 0)
        };
        let bits = bits
            | if self.driver_seen && !self.driver_ok {
                fault_bits::COMMAND_LOST
            } else {
                0
            };
        self.hb.tick(t, state, bits, &mut self.tx, out);
    }

    fn safe_state(&mut self, _t: f64, out: &mut dyn FnMut(Frame)) {
        use sig::brake_command as bc;
        let mut v = [0.0; bc::SIGNALS];
        v[bc::LEVEL] = 8.0;
        v[bc::EB_LATCHED] = 1.0;
        v[bc::MODE] = 3.0;
        out(frame::build(self.cmd_msg, &v, &mut self.tx));
        out(self.hb.frame(NodeState::SafeState, 0, &mut self.tx));
    }

    fn events(&self) -> &[String] {
        &self.events
    }

    fn on_bus_off(&mut self, t: f64) {
        super::report_bus_off(&mut self.hb, &mut self.events, t);
    }

    fn report(&self) -> RoleReport {
        let mut events = self.events.clone();
        for n in &self.nodes {
            if n.missing {
                events.push(format!("at the end: node {} missing", n.name));
            } else if n.faulty {
                events.push(format!("at the end: node {} faulty", n.name));
            }
        }
        RoleReport {
            name: "CCU".into(),
            e2e: sum_counts(
                [&self.driver, &self.motion]
                    .into_iter()
                    .chain(self.nodes.iter().map(|n| &n.rx)),
            ),
            events,
        }
    }
}
