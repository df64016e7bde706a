//! A role as a CANopen node on the bus: its NMT slave, its heartbeat producer, its SDO server
//! over the common objects, and in the CCU the NMT master. Pure: frames and ticks in, frames
//! out. The role's own step runs in every NMT state (its physics and timers do not depend on
//! a master); what it sends and takes are PDOs, which pass in `Operational` only.

use super::cob;
use super::emcy::Emcy;
use super::live::Live;
use super::nmt::{Command, Nmt, NmtChange, State};
use super::od::Common;
use super::pdo::Pdos;
use super::sdo::SdoServer;
use super::watch::NodeWatch;
use crate::node::heartbeat::Cadence;
use crate::node::liveness::Passed;
use crate::node::report::CanopenReport;
use crate::node::role::{RoleId, Tick};
use crate::wire::frame::Frame;
use serde::Serialize;

/// Who starts the nodes (`--nmt`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Startup {
    /// The CCU is the NMT master: it starts every node at its boot and each node whose boot-up
    /// it hears later. Without a CCU on the bus, the nodes wait in pre-operational.
    #[default]
    Master,
    /// Every node enters operational by itself after its boot-up (a bus without a master).
    SelfStart,
    /// A rig's NMT master starts the nodes; the CCU sends no NMT command.
    Rig,
}

/// What a frame was to the node's CANopen part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// A PDO: the role's, if the node is operational.
    Pdo,
    /// A service frame the CANopen part took (NMT, SDO, a heartbeat).
    Service,
    /// A response to the role's own SDO client (the CCU's, forming the train).
    Client,
}

/// The frames one tick's services send beside the watched nodes' (an EMCY, a start each):
/// boot-up, a heartbeat, an SDO response, the node's own EMCY. The outbox is this large from
/// the start, so that a tick does not allocate.
const OUTBOX: usize = 8;

/// One node's CANopen part.
#[derive(Debug, Clone)]
pub struct Slave {
    nmt: Nmt,
    sdo: SdoServer,
    od: Common,
    live: Live,
    pdo: Pdos,
    startup: Startup,
    /// The CCU: the NMT master, unless a rig's master stands in.
    master: bool,
    /// The heartbeat's cadence (none: a producer time of 0), at a tick of `tick_us`.
    every: Option<Cadence>,
    tick_us: u64,
    /// The train moves, as the role last heard, and the tick it heard it at: NMT stop,
    /// pre-operational and reset wait for standstill. What is older than `motion_timeout`
    /// ticks (the motion lost) counts as moving.
    moving: bool,
    heard_at: Option<Tick>,
    motion_timeout: u64,
    /// The vehicle's own motion, never stale (and its tick is not a frame's stamp: on SocketCAN
    /// a stamp is the kernel's arrival time, another clock).
    own: bool,
    /// The producer heartbeat time a reset restores (CiA 301: its power-on value).
    hb_default: u16,
    /// The node's parameters a reset node restores.
    params_default: super::od::NodeParams,
    out: Vec<Frame>,
    /// The boot-up message is due at the next tick.
    announce: bool,
    /// The CCU: the other nodes' heartbeats and emergencies.
    pub watch: NodeWatch,
    /// NMT commands refused while the train moved.
    pub refused: u64,
    /// The CCU forming the train: it starts the nodes itself, once formed, and these are the
    /// SDO responses its client takes.
    forming: Vec<u32>,
}

impl Slave {
    /// `role`'s CANopen part: node `od.node`, a heartbeat at `od.heartbeat_ms`, ticks of `tick_us`.
    pub fn new(
        role: RoleId,
        od: Common,
        startup: Startup,
        tick_us: u64,
        motion_timeout: u64,
    ) -> Self {
        let every = heartbeat_cadence(od.heartbeat_ms, tick_us, od.node);
        let hb_default = od.heartbeat_ms;
        let params_default = od.params;
        let mut s = Self {
            nmt: Nmt::new(od.node),
            sdo: SdoServer::default(),
            od,
            live: Live::default(),
            pdo: Pdos::default(),
            startup,
            master: role == RoleId::Ccu && startup == Startup::Master,
            every,
            tick_us,
            moving: true,
            heard_at: None,
            motion_timeout,
            own: false,
            hb_default,
            params_default,
            out: Vec::with_capacity(OUTBOX),
            announce: false,
            watch: NodeWatch::default(),
            refused: 0,
            forming: Vec::new(),
        };
        s.boot();
        s
    }

    /// Initialisation ends at once (at power-on, and after a reset), so that no frame is lost
    /// to a first tick that came late: the node is pre-operational, and operational if it
    /// starts itself. Its boot-up message goes out at its next tick.
    fn boot(&mut self) {
        // A reset restores the communication parameters and ends a transfer under way.
        self.od.heartbeat_ms = self.hb_default;
        self.every = heartbeat_cadence(self.hb_default, self.tick_us, self.nmt.id());
        self.sdo = SdoServer::default();
        if self.nmt.boot().is_some() {
            self.announce = true;
            if self.master || self.startup == Startup::SelfStart {
                self.nmt.on_command(&Command::Start.bytes(self.node()));
            }
        }
    }

    pub fn state(&self) -> State {
        self.nmt.state()
    }

    pub fn node(&self) -> u8 {
        self.nmt.id()
    }

    /// PDOs go out and are taken.
    pub fn pdos(&self) -> bool {
        self.nmt.pdos()
    }

    /// The role heard at tick `k` (a frame's stamp) whether the train moves.
    pub fn heard_motion(&mut self, k: Tick, moving: bool) {
        self.moving = moving;
        self.heard_at = Some(k);
    }

    /// The vehicle knows whether the train moves: its own motion, not a frame's.
    pub fn own_motion(&mut self, moving: bool) {
        if let super::own::Own::Train(t) = &mut self.od.own {
            t.standing = !moving;
        }
        self.moving = moving;
        self.own = true;
    }

    /// Whether the train may move at tick `at`: it moved when last heard, or that is older than the motion timeout.
    fn moving_at(&self, at: Tick) -> bool {
        self.moving
            || (!self.own
                && self
                    .heard_at
                    .is_none_or(|t| at.0 > t.0 + self.motion_timeout))
    }

    /// What the report gives of the node.
    pub fn report(&self) -> CanopenReport {
        CanopenReport {
            node: self.node(),
            state: self.state(),
            nmt_refused: self.refused,
            heard: self.watch.nodes.clone(),
        }
    }

    /// The node's PDOs: those it sends and those it takes, each of these with its receiver's
    /// deadline in ticks; on SYNC if `sync`. Their signals are its live values (0x2000 + i,
    /// 0x2100 + i), which its PDO mapping objects map.
    pub fn serve_pdos(
        &mut self,
        sent: Vec<&'static crate::wire::MessageDef>,
        heard: &[(&'static crate::wire::MessageDef, u64)],
        sync: bool,
    ) {
        self.live = Live::of(sent, heard.iter().map(|(m, _)| *m).collect());
        let deadline = |m: &crate::wire::MessageDef| {
            heard
                .iter()
                .find(|(h, _)| h.id == m.id)
                .map_or(0, |(_, d)| *d)
        };
        self.pdo = Pdos::default()
            .with_tx(self.live.sent_objects().map(|(_, m)| m), self.tick_us, sync)
            .with_rx(
                self.live.heard_objects().map(|(_, m)| (m, deadline(m))),
                self.tick_us,
                sync,
            );
    }

    /// The receive timeout, in ticks, if a write (or a reset node) changed it since the last
    /// call: the role's receivers follow it, and so do the RPDOs' deadlines (`deadline` gives
    /// an RPDO's, in ticks, once the receivers have it).
    pub fn take_retime(&mut self) -> Option<u32> {
        std::mem::take(&mut self.od.retimed).then_some(self.od.params.timeout_ticks)
    }

    /// The RPDOs' deadlines follow the receivers'.
    pub fn retime_rpdos(&mut self, deadline: &dyn Fn(u32) -> Option<u64>) {
        self.pdo.retime_rx(deadline, self.tick_us);
    }

    /// The live objects, for the EDS.
    pub fn live(&self) -> &Live {
        &self.live
    }

    /// The PDO objects, for the EDS.
    pub fn pdo(&self) -> &Pdos {
        &self.pdo
    }

    /// The common objects, for the EDS.
    pub fn od(&self) -> &Common {
        &self.od
    }

    /// Lent out for the role's step, which records the PDOs it sends.
    pub fn live_mut(&mut self) -> &mut Live {
        &mut self.live
    }

    /// The node hears the heartbeats and emergencies of `nodes` (the CCU: the train's).
    pub fn watch(&mut self, nodes: impl Iterator<Item = u8>) {
        self.watch = NodeWatch::of(nodes);
        self.out.reserve(OUTBOX + 2 * self.watch.nodes.len());
    }

    /// The IDs the node takes besides its role's: NMT, its SDO requests, and (the master) the
    /// heartbeats of every node.
    pub fn rx_ids(&self, out: &mut Vec<u32>) {
        out.push(cob::NMT);
        out.push(cob::sdo_rx(self.node()));
        self.watch.ids(out);
        out.extend(&self.forming);
    }

    /// A frame from the bus.
    pub fn on_frame(&mut self, f: &Frame, at: Tick) -> FrameKind {
        let data = f.payload();
        if f.id == cob::NMT {
            self.on_nmt(data, at);
            return FrameKind::Service;
        }
        if f.id == cob::sdo_rx(self.node()) {
            if let (Ok(req), true) = (<[u8; 8]>::try_from(data), self.nmt.sdo()) {
                let state = self.nmt.state();
                let mut dict = NodeDict {
                    common: &mut self.od,
                    live: &self.live,
                    pdo: &self.pdo,
                };
                if let Some(resp) = self.sdo.on_request(&req, &mut dict, state) {
                    self.push(cob::sdo_tx(self.node()), &resp);
                }
                // A producer heartbeat time written takes effect at once (0: none).
                self.every = heartbeat_cadence(self.od.heartbeat_ms, self.tick_us, self.nmt.id());
            }
            return FrameKind::Service;
        }
        if self.forming.contains(&f.id) {
            return FrameKind::Client;
        }
        if let Some(booted) = self.watch.on_frame(f.id, data, at) {
            // The master starts a node that booted after it (a reset, a late power-on); forming
            // the train, it starts the train's nodes once formed.
            if let (Some(n), true, true) = (booted, self.master, self.forming.is_empty()) {
                self.push(cob::NMT, &Command::Start.bytes(n));
            }
            return FrameKind::Service;
        }
        FrameKind::Pdo
    }

    fn on_nmt(&mut self, data: &[u8], at: Tick) {
        let leaves = data
            .first()
            .and_then(|&cs| Command::of_specifier(cs))
            .is_some_and(|c| c != Command::Start);
        let ours = data.len() == 2 && data.get(1).is_some_and(|&to| to == 0 || to == self.node());
        // One unauthenticated frame must not take a brake node out of the loop at speed (a
        // node already out of it, pre-operational or stopped, may reset).
        if leaves && ours && self.nmt.pdos() && self.moving_at(at) {
            self.refused = self.refused.saturating_add(1);
            return;
        }
        // A reset node keeps its control state (a latched EB is not a frame's to forget):
        // its communication boots again.
        if let NmtChange::Reset { node } = self.nmt.on_command(data) {
            // A reset node restores its application's parameters too (CiA 301 §7.3.2.2.3).
            if node && self.od.params != self.params_default {
                self.od.params = self.params_default;
                self.od.retimed = true;
            }
            self.boot();
        }
    }

    /// The services' frames for tick `k`: boot-up (and the master's start), the heartbeat if
    /// one fell due in the ticks `passed`, the SDO response.
    pub fn tick(&mut self, k: Tick, passed: Passed, send: &mut dyn FnMut(Frame)) {
        let node = self.node();
        if std::mem::take(&mut self.announce) {
            self.push(
                cob::heartbeat(u32::from(node)),
                &[State::Initialising.heartbeat_byte()],
            );
            if self.master && self.forming.is_empty() {
                self.push(cob::NMT, &Command::Start.bytes(0));
            }
        } else if self.every.is_some_and(|c| c.due(k, passed)) {
            let b = self.nmt.state().heartbeat_byte();
            self.push(cob::heartbeat(u32::from(node)), &[b]);
        }
        self.flush(send);
    }

    /// A fault began or ended: the error register and history follow, and the EMCY goes out
    /// with the services' next frames, but not from a stopped node (CiA 301: NMT and the
    /// heartbeat only).
    pub fn emergency(&mut self, e: Emcy) {
        let data = self.od.errors.record(e);
        if self.nmt.sdo() {
            self.push(cob::emcy(self.node()), &data);
        }
    }

    /// The frames raised since the last tick (an EMCY from the role's step), now.
    pub fn flush(&mut self, send: &mut dyn FnMut(Frame)) {
        for f in self.out.drain(..) {
            send(f);
        }
    }

    fn push(&mut self, id: u32, data: &[u8]) {
        if let Some(f) = Frame::from_parts(id, data) {
            self.out.push(f);
        }
    }
}

#[path = "slave/dict.rs"]
mod dict;
#[path = "slave/train.rs"]
mod train;
pub use dict::heartbeat_ms;
use dict::{NodeDict, heartbeat_cadence};

#[cfg(test)]
mod tests;
