//! The central control unit: turns the driver's command into the train-level BrakeCommand every
//! tick, latches EB until standstill and a release, and watches every node's heartbeat.

use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::watched::State;
use super::{
    Cause, Heartbeat, Latch, Link, NodeState, Values, Watched, fault_bits, ids, sum_counts,
};
use crate::model::consist::CarKind;
use crate::model::curves::BrakeLevel;
use crate::wire::frame::{self, Frame};
use crate::wire::{MessageDef, e2e, sig};

/// A node that has sent no heartbeat yet counts as missing only after this long from the start,
/// s: every node sends its first one at its first tick, and this leaves them five cycles.
const GRACE_S: f64 = 0.5;

/// The driver's command as the CCU has it: never heard (no desk yet: nothing to lose), heard,
/// or lost after it was heard (EB latches).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CommandLink {
    Unheard,
    Heard,
    Lost,
}

struct Watch {
    node: RoleId,
    rx: Watched,
    missing: bool,
    faulty: bool,
    /// A node of the train (all of a consist given; those formed, on a train formed on the
    /// bus), and the tick it became one: its grace counts from there.
    expected: bool,
    from: Tick,
}

impl Watch {
    /// The watch of `node`'s NodeStatus; `expected`: a node of the train from the start.
    fn of(node: RoleId, cfg: &NodeConfig, expected: bool) -> Result<Self, NodeError> {
        let msg = ids::message(ids::node_status(node), &format!("NodeStatus of {node}"))?;
        Ok(Self {
            node,
            rx: Watched::per_cycle(msg, cfg),
            missing: false,
            faulty: false,
            expected,
            from: Tick(0),
        })
    }
}

pub struct Ccu {
    core: RoleCore,
    cmd_msg: &'static MessageDef,
    /// The node's own desk (DriverCommandAuth), and a rig's (DriverCommand, E2E only): the
    /// rig's is taken only while the authenticated one has never spoken.
    desk: Watched,
    driver: Watched,
    motion: Watched,
    nodes: Vec<Watch>,
    handle: BrakeLevel,
    loop_closed: bool,
    command: CommandLink,
    standstill: bool,
    latched: Option<Latch>,
    grace: Tick,
    /// The node plays its own desk in this process: a rig's DriverCommand is never taken.
    own_desk: bool,
    /// The train forms on the bus (`--consist auto`).
    forming: Option<Box<forming::Forming>>,
}

impl Ccu {
    pub fn new(cfg: &NodeConfig) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let mut expected = vec![RoleId::Vehicle];
        expected.extend((1..=c.units().len()).map(RoleId::Ebcu));
        for (i, k) in c.kinds().iter().enumerate() {
            if *k == CarKind::Motor {
                expected.push(RoleId::Tcu(i + 1));
            }
        }
        let nodes = (expected.into_iter())
            .map(|node| Watch::of(node, cfg, true))
            .collect::<Result<Vec<_>, NodeError>>()?;
        let driver_msg = ids::message(Some(sig::driver_command::FIRST_ID), "DriverCommand")?;
        let desk_msg = ids::message(
            Some(sig::driver_command_auth::FIRST_ID),
            "DriverCommandAuth",
        )?;
        let hb = Heartbeat::new(ids::node_status(RoleId::Ccu), "NodeStatus of the CCU", cfg)?;
        let mut core = RoleCore::new(RoleId::Ccu, Some(hb), cfg);
        if let Some(co) = &mut core.co {
            // The CCU hears the heartbeats (the boot-ups, for the NMT master) and emergencies
            // of the train's nodes, the desk's among them.
            let train = nodes.iter().map(|w| w.node).chain([RoleId::Driver]);
            co.watch(train.filter_map(|r| super::canopen::node_id(r).ok()));
        }
        Ok(Self {
            core,
            grace: cfg.tick_at(GRACE_S),
            cmd_msg: ids::message(Some(sig::brake_command::FIRST_ID), "BrakeCommand")?,
            // The desk sends at its own cycle: its timeout counts its cycles, not ticks.
            desk: Watched::per_cycle(desk_msg, cfg),
            driver: Watched::per_cycle(driver_msg, cfg),
            motion: Watched::new(
                ids::message(Some(sig::vehicle_motion::FIRST_ID), "VehicleMotion")?,
                cfg,
            ),
            nodes,
            handle: BrakeLevel::Release,
            loop_closed: true,
            command: CommandLink::Unheard,
            standstill: false,
            latched: None,
            own_desk: false,
            forming: None,
        })
    }

    /// A CCU beside the node's own desk (`--roles` with `driver`): it takes no rig's
    /// DriverCommand, not even before its desk has spoken.
    pub fn with_own_desk(self, own_desk: bool) -> Self {
        Self { own_desk, ..self }
    }

    /// Whether a rig's DriverCommand may stand for the desk now.
    fn rig_desk(&self) -> bool {
        !self.own_desk && self.desk.state() == State::NoData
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
        self.nodes
            .iter()
            .any(|n| n.expected && (n.missing || n.faulty))
    }

    /// A node is missing when its heartbeat is lost (the watched timeout, N of its cycles), or
    /// when it has sent none by the end of the grace.
    fn watch_nodes(&mut self, k: Tick) {
        for n in &mut self.nodes {
            let link = n.rx.judge(&self.core.live);
            if !n.expected {
                (n.missing, n.faulty) = (false, false);
                continue;
            }
            let missing = match link {
                Link::Lost => true,
                Link::Waiting => k.0 > n.from.0 + self.grace.0,
                Link::Fresh => false,
            };
            if missing != n.missing {
                let node = n.node;
                self.core.event(k, Cause::NodeMissing { node, missing });
                n.missing = missing;
            }
        }
    }

    fn latch(&mut self, k: Tick) {
        let cause = if self.command == CommandLink::Lost {
            Some(Latch::DriverLost)
        } else if !self.loop_closed {
            Some(Latch::LoopOpen)
        } else if self.handle == BrakeLevel::Emergency {
            Some(Latch::Handle)
        } else {
            None
        };
        match (self.latched, cause) {
            (None, Some(why)) => {
                self.latched = Some(why);
                self.core.event(k, Cause::EbLatched { why });
            }
            (Some(_), None) if self.standstill && self.handle == BrakeLevel::Release => {
                self.latched = None;
                self.core.event(k, Cause::EbReleased);
            }
            _ => {}
        }
    }

    fn command(&mut self) -> Frame {
        use sig::brake_command as bc;
        let mut v = [0.0; bc::SIGNALS];
        v[bc::LEVEL] = frame::level_code(self.level());
        let (latched, mode) = match self.latched {
            Some(_) => (bc::EbLatched::Yes, bc::Mode::Emergency),
            None if self.missing_any() => (bc::EbLatched::No, bc::Mode::Degraded),
            None => (bc::EbLatched::No, bc::Mode::Normal),
        };
        v[bc::EB_LATCHED] = latched.phys();
        v[bc::MODE] = mode.phys();
        frame::build(self.cmd_msg, &v, &mut self.core.tx)
    }
}

impl Ccu {
    fn on_driver(&mut self, v: &Values) {
        use sig::driver_command as dc;
        self.handle = frame::level_from_code(v.at(dc::BRAKE_HANDLE));
        self.loop_closed = dc::EmergencyLoop::from_phys(v.at(dc::EMERGENCY_LOOP))
            == Some(dc::EmergencyLoop::Closed);
        self.command = CommandLink::Heard;
    }

    fn on_motion(&mut self, v: &Values) {
        use sig::vehicle_motion as vm;
        self.standstill =
            vm::Standstill::from_phys(v.at(vm::STANDSTILL)) == Some(vm::Standstill::Standstill);
    }

    /// Node `i`'s status, handed at tick `k`.
    fn on_status(&mut self, i: usize, v: &Values, k: Tick) {
        let faulty = NodeState::from_phys(v.at(sig::node_status::STATE)) == Some(NodeState::Fault);
        if let Some(n) = self.nodes.get_mut(i)
            && n.expected
            && faulty != n.faulty
        {
            n.faulty = faulty;
            let node = n.node;
            self.core.event(k, Cause::NodeFault { node, faulty });
        }
    }
}

impl Role for Ccu {
    role_core!();

    fn frame(&mut self, rx: &Received) -> bool {
        let f = &rx.frame;
        if self.forming.is_some() && super::canopen::cob::is_sdo_tx(f.id) {
            return self.on_sdo(rx);
        }
        if let Some(d) = self.desk.accept(rx) {
            self.on_driver(&d.v);
        } else if rx.frame.id == self.driver.msg.id {
            // The rig's desk only while the node's own has never spoken: after that, a
            // DriverCommand is no one's to act on (nor delivered, nor counted as acted on).
            if !self.rig_desk() {
                return false;
            }
            let Some(d) = self.driver.accept(rx) else {
                return false;
            };
            self.on_driver(&d.v);
        } else if let Some(d) = self.motion.accept(rx) {
            self.on_motion(&d.v);
            self.core.heard_motion(rx.at, !self.standstill);
        } else if let Some(i) = self.nodes.iter().position(|n| n.rx.msg.id == f.id)
            && let Some(d) = self.nodes.get_mut(i).and_then(|n| n.rx.accept(rx))
        {
            self.on_status(i, &d.v, rx.k);
        } else {
            return false;
        }
        true
    }

    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        let (desk, rig) = (
            self.desk.judge(&self.core.live),
            self.driver.judge(&self.core.live),
        );
        let link = if self.rig_desk() { rig } else { desk };
        if link == Link::Lost && self.command == CommandLink::Heard {
            self.command = CommandLink::Lost;
            self.core.event(k, Cause::DriverLost);
        }
        self.motion.judge(&self.core.live);
        self.form(k);
        self.watch_nodes(k);
        self.latch(k);
        let f = self.command();
        out(f);
        let (state, mut bits) = if self.missing_any() {
            (NodeState::Degraded, fault_bits::NODE_MISSING)
        } else {
            (NodeState::Operational, 0)
        };
        if self.command == CommandLink::Lost {
            bits |= fault_bits::COMMAND_LOST;
        }
        self.core.heartbeat(k, passed, state, bits, out);
    }

    fn safe_state(&mut self, out: &mut dyn FnMut(Frame)) {
        use sig::brake_command as bc;
        let mut v = [0.0; bc::SIGNALS];
        v[bc::LEVEL] = frame::level_code(BrakeLevel::Emergency);
        v[bc::EB_LATCHED] = bc::EbLatched::Yes.phys();
        v[bc::MODE] = bc::Mode::Safe.phys();
        out(frame::build(self.cmd_msg, &v, &mut self.core.tx));
        self.core.safe_heartbeat(0, out);
    }

    fn receivers(&self) -> Vec<&Watched> {
        [&self.desk, &self.driver, &self.motion]
            .into_iter()
            .chain(self.nodes.iter().map(|n| &n.rx))
            .collect()
    }

    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        [&mut self.desk, &mut self.driver, &mut self.motion]
            .into_iter()
            .chain(self.nodes.iter_mut().map(|n| &mut n.rx))
            .collect()
    }

    fn e2e(&self) -> e2e::Counts {
        sum_counts(
            [&self.desk, &self.driver, &self.motion]
                .into_iter()
                .chain(self.nodes.iter().map(|n| &n.rx)),
        )
    }

    /// The nodes still missing or faulty at the end.
    fn finish_report(&self, r: &mut super::RoleReport) {
        r.missing_at_end = self
            .nodes
            .iter()
            .filter(|n| n.expected && n.missing)
            .map(|n| n.node)
            .collect();
        r.faulty_at_end = self
            .nodes
            .iter()
            .filter(|n| n.expected && !n.missing && n.faulty)
            .map(|n| n.node)
            .collect();
    }
}

mod forming;
mod train;

#[cfg(test)]
mod tests;
