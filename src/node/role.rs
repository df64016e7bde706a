//! What every role is: its identity, what it is built from, the trait the shell drives, and
//! the provided steps that drive its shared part (`role_core`).

use super::canopen::slave::{FrameKind, Slave};
use super::event::RoleEvent;
use super::heartbeat::fault_bits;
use super::liveness::Passed;
pub use super::report::{Intrusion, RoleReport};
pub use super::role_core::RoleCore;
use super::watched::Watched;
use crate::wire::e2e;
use crate::wire::frame::Frame;
use serde::Serialize;
use std::fmt;
use thiserror::Error;

/// The tick index: tick k is due k periods after the run's epoch (tick 1 is the first wake).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize)]
pub struct Tick(pub u64);

#[derive(Debug, Clone, PartialEq, Error)]
pub enum NodeError {
    #[error("the DBC has no {what}")]
    NoMessage { what: String },
    #[error("{what}: not supported yet")]
    Unsupported { what: &'static str },
    #[error("{what} {index} does not exist in consist {consist}")]
    NoSuchInstance {
        what: &'static str,
        index: usize,
        consist: String,
    },
}

/// A role of the node, by what it serves. Units and cars count from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoleId {
    Driver,
    Ccu,
    Ebcu(usize),
    Tcu(usize),
    Vehicle,
}

impl fmt::Display for RoleId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RoleId::Driver => f.write_str("driver"),
            RoleId::Ccu => f.write_str("CCU"),
            RoleId::Ebcu(u) => write!(f, "EBCU{u:02}"),
            RoleId::Tcu(c) => write!(f, "TCU{c:02}"),
            RoleId::Vehicle => f.write_str("vehicle"),
        }
    }
}

impl RoleId {
    /// Its node (`BU_`) in the DBC.
    pub fn dbc_node(self) -> &'static str {
        match self {
            RoleId::Driver => "DriverDesk",
            RoleId::Ccu => "CCU",
            RoleId::Ebcu(_) => "EBCU",
            RoleId::Tcu(_) => "TCU",
            RoleId::Vehicle => "Vehicle",
        }
    }
}

impl RoleId {
    /// Its name in a key file: `CCU`, `EBCU03`, `TCU07`, `Vehicle`, `DriverDesk`.
    pub fn key_name(self) -> String {
        match self {
            RoleId::Driver => "DriverDesk".into(),
            RoleId::Vehicle => "Vehicle".into(),
            other => other.to_string(),
        }
    }
}

impl Serialize for RoleId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

pub use super::config::{
    DEFAULT_MAX_LOST, DEFAULT_TIMEOUT_TICKS, FEEDBACK_DELAY_TICKS, NodeConfig,
};

/// A frame handed to a role: the tick it is handed at, and the tick it is stamped with on the
/// bus (its sender's tick on the virtual bus; the tick it arrived in on SocketCAN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    pub k: Tick,
    pub at: Tick,
    pub frame: Frame,
}

impl Received {
    /// A frame stamped at tick `at`, handed over at `k`.
    pub fn at_tick(k: Tick, at: Tick, frame: Frame) -> Self {
        Self { k, at, frame }
    }
}

/// The `core`/`core_mut` pair of a role whose shared part is its field `core`.
macro_rules! role_core {
    () => {
        fn core(&self) -> &$crate::node::RoleCore {
            &self.core
        }
        fn core_mut(&mut self) -> &mut $crate::node::RoleCore {
            &mut self.core
        }
    };
}
pub(crate) use role_core;

/// A role: the pure logic of one node. The shell hands it, each tick, every frame that arrived
/// since the last (`on_frame`), then the tick (`on_tick`), and sends what it produced. A role
/// implements `frame` and `step`; the provided `on_frame` and `on_tick` keep its liveness and
/// catch up: a tick handled late steps the role over every tick that passed.
pub trait Role: Send {
    fn core(&self) -> &RoleCore;
    fn core_mut(&mut self) -> &mut RoleCore;
    /// A frame from the bus, before the tick it is handed at: whether a receiver delivered it
    /// (the role acts on it).
    fn frame(&mut self, rx: &Received) -> bool;
    /// Tick `k`, `passed.ticks` (≥ 1) after the last one handled: the role's control step over
    /// each of them, sending its frames for `k`.
    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame));
    /// On shutdown: put the role's safe state on the bus.
    fn safe_state(&mut self, out: &mut dyn FnMut(Frame));
    /// Every receiver's E2E counts, added up.
    fn e2e(&self) -> e2e::Counts;
    /// Its receivers (at the start and the end of a run only: this allocates).
    fn receivers(&self) -> Vec<&Watched> {
        Vec::new()
    }
    /// Its receivers, to retime (a parameter written by SDO, which allocates: rarely).
    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        Vec::new()
    }
    /// The IDs it receives: its port's filter (on SocketCAN, `CAN_RAW_FILTER` in the kernel).
    fn rx_ids(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = self.receivers().iter().map(|w| w.msg.id).collect();
        if let Some(co) = &self.core().co {
            co.rx_ids(&mut ids);
        }
        ids
    }

    /// A frame from the bus; whether the role acts on it. Its CANopen part takes the service
    /// frames; the role, the PDOs while the node is operational. A service frame is never
    /// "acted on" in the ledger's sense: CiA 301 authenticates none, and none steers the
    /// brake (an NMT stop waits for standstill, a parameter for pre-operational; heartbeats and
    /// EMCY reach the report as heard). docs/canopen.md, "What a forged service frame can do".
    fn on_frame(&mut self, rx: &Received) -> bool {
        let core = self.core_mut();
        if core.off_for(rx.k) {
            return false;
        }
        core.live.saw(rx.at);
        // A silent node answers nothing: its services queue nothing it would never send.
        if let (Some(co), false) = (&mut core.co, core.silenced) {
            match co.on_frame(&rx.frame, rx.at) {
                FrameKind::Service => {
                    if let Some(t) = co.take_retime() {
                        self.retime(t);
                    }
                    return false;
                }
                // The CCU's own client: the formation's, in any NMT state.
                FrameKind::Client => return self.frame(rx),
                FrameKind::Pdo if !co.pdos() => return false,
                FrameKind::Pdo => co.live_mut().heard(&rx.frame),
            }
        }
        self.frame(rx)
    }
    /// The receivers' timeout is `timeout_ticks` of each one's cycles, and the RPDOs'
    /// deadlines follow.
    fn retime(&mut self, timeout_ticks: u32) {
        let mut deadlines: Vec<(u32, u64)> = Vec::new();
        for w in self.receivers_mut() {
            w.retime(timeout_ticks);
            deadlines.push((w.msg.id, w.deadline_ticks()));
        }
        if let Some(co) = &mut self.core_mut().co {
            let of = |id: u32| deadlines.iter().find(|(i, _)| *i == id).map(|(_, d)| *d);
            co.retime_rpdos(&of);
        }
    }
    /// Tick `k`; a tick at or before the last one handled, or one the role is silent in, does
    /// nothing.
    fn on_tick(&mut self, k: Tick, out: &mut dyn FnMut(Frame)) {
        let core = self.core_mut();
        if core.off_at(k) || core.silent_at(k) {
            return;
        }
        let passed = core.live.tick(k);
        if passed.ticks == 0 {
            return;
        }
        if passed.dead > 0 {
            core.pending |= fault_bits::TICK_OVERRUN;
        }
        if passed.ticks > 1 {
            core.skip_missed(k, passed);
        }
        if let Some(co) = &mut core.co {
            co.tick(k, passed, out);
        }
        // Lent out for the step, which borrows the whole role.
        let mut signer = std::mem::take(&mut core.signer);
        let mut live = core.co.as_mut().map(|co| std::mem::take(co.live_mut()));
        let pdos = core.pdos();
        // The step runs in every NMT state; its PDOs leave in operational only.
        self.step(k, passed, &mut |mut f| {
            if pdos {
                signer.sign(k, &mut f);
                if let Some(l) = &mut live {
                    l.sent(&f);
                }
                out(f)
            }
        });
        let core = self.core_mut();
        core.signer = signer;
        if let Some(co) = &mut core.co {
            if let Some(l) = live {
                *co.live_mut() = l;
            }
            co.flush(out);
        }
    }
    /// On shutdown: the role's safe state, signed at the last tick handled.
    fn on_safe_state(&mut self, out: &mut dyn FnMut(Frame)) {
        let k = self.core().live.last();
        if self.core().silenced || self.core().never_on() {
            return;
        }
        let mut signer = std::mem::take(&mut self.core_mut().signer);
        let pdos = self.core().pdos();
        self.safe_state(&mut |mut f| {
            if pdos {
                signer.sign(k, &mut f);
                out(f)
            }
        });
        // The last EMCY and SDO response go out with the safe state.
        if let Some(co) = &mut self.core_mut().co {
            co.flush(out);
        }
        self.core_mut().signer = signer;
    }
    fn id(&self) -> RoleId {
        self.core().id
    }
    /// The state changes so far (the shell logs new ones as they come, without copying).
    fn events(&self) -> &[RoleEvent] {
        &self.core().events
    }
    /// The role's port saw the controller go bus-off (an error frame): the role reports itself
    /// degraded with the BUS_ERROR fault bit from now on. Its frames go on: on a real controller
    /// they cannot leave, and every receiver's timeout then brings its own safe reaction.
    fn on_bus_off(&mut self, k: Tick) {
        self.core_mut().bus_off(k);
    }
    /// What a role adds to its report at the end of a run (the CCU: the nodes still missing).
    fn finish_report(&self, _r: &mut RoleReport) {}
    fn report(&self) -> RoleReport {
        let (missed, dead, stalls) = self.core().live.overruns();
        let mut r = RoleReport::new(self.id(), self.e2e(), self.events().to_vec());
        r.ticks_missed = missed;
        r.ticks_dead = dead;
        r.host_stalls = stalls;
        for w in self.receivers() {
            let f = w.foreign();
            if let Some(first) = f.first {
                r.intrusions.push(Intrusion {
                    id: w.msg.id,
                    message: w.msg.name,
                    frames: f.frames,
                    since_s: self.core().t_of(first),
                    last_s: self.core().t_of(f.last),
                });
            }
        }
        r.canopen = self.core().co.as_ref().map(Slave::report);
        self.finish_report(&mut r);
        r
    }
}

/// A role's node serves the PDOs its receivers take (its RPDOs), each with its deadline.
pub fn serve_rpdos(r: &mut dyn Role, cfg: &NodeConfig) {
    use super::canopen::cob::is_service;
    let heard: Vec<_> = (r.receivers().iter())
        .filter(|w| !is_service(w.msg.id))
        .map(|w| (w.msg, w.deadline_ticks()))
        .collect();
    let core = r.core_mut();
    if let Some(co) = &mut core.co {
        let sent = co.live().sent_objects().map(|(_, m)| m).collect();
        co.serve_pdos(sent, &heard, cfg.sync_pdos);
    }
}
