//! The part every role shares: who it is, its heartbeat, TX counters, events, liveness, its
//! signer, and its CANopen node.

use super::canopen::emcy::Emcy;
use super::canopen::od::{Common, revision};
use super::canopen::slave::{Slave, heartbeat_ms};
use super::event::{Cause, RoleEvent};
use super::heartbeat::{Heartbeat, fault_bits};
use super::keys::Signer;
use super::liveness::{Liveness, Passed};
use super::role::{NodeConfig, RoleId, Tick};
use crate::wire::frame::{Frame, TxCounters};

/// The part every role shares: who it is, its heartbeat, its alive counters, its events, and
/// which ticks the bus was alive in.
#[derive(Debug, Clone)]
pub struct RoleCore {
    pub id: RoleId,
    pub tx: TxCounters,
    pub hb: Option<Heartbeat>,
    pub events: Vec<RoleEvent>,
    pub live: Liveness,
    pub signer: Signer,
    /// The node's CANopen part: NMT, heartbeat, SDO (none for a role with no node-ID).
    pub co: Option<Slave>,
    tick_s: f64,
    /// Fault bits for the next heartbeat only (a tick overrun).
    pub(super) pending: u16,
    /// From this tick on the role sends nothing (a planned `--fault`, the desk's timeline end).
    silent_from: Option<Tick>,
    /// It reached that tick.
    pub(super) silenced: bool,
    /// The role is off the bus before this tick (a unit coupled later: `--couple`).
    powered_from: Option<Tick>,
}

impl RoleCore {
    /// The tick, µs.
    pub fn tick_us(&self) -> u64 {
        ((self.tick_s * 1e6).round() as u64).max(1)
    }

    /// A role that sends the heartbeat `hb` (none for the driver's desk).
    pub fn new(id: RoleId, hb: Option<Heartbeat>, cfg: &NodeConfig) -> Self {
        Self {
            id,
            tx: TxCounters::default(),
            hb,
            events: Vec::new(),
            live: Liveness::new(cfg.window()),
            signer: Signer::new(id, cfg),
            co: Self::canopen(id, cfg),
            tick_s: cfg.tick_s,
            pending: 0,
            silent_from: None,
            silenced: false,
            powered_from: None,
        }
    }

    fn canopen(id: RoleId, cfg: &NodeConfig) -> Option<Slave> {
        let params = super::canopen::od::NodeParams {
            tick_us: u32::try_from(cfg.tick_us()).unwrap_or(u32::MAX),
            timeout_ticks: cfg.timeout_ticks,
            max_timeout: cfg.timeout_ticks,
            max_lost: cfg.max_lost,
        };
        let od = Common::of(id, heartbeat_ms(), revision())
            .ok()?
            .with_params(params);
        // The motion is stale past the receivers' timeout; until it is heard, the train moves.
        let stale = u64::from(cfg.timeout_ticks.max(1)) + 1;
        let mut co = Slave::new(id, od, cfg.nmt, cfg.tick_us(), stale);
        // Its RPDOs come with its receivers (`Plan::build`).
        co.serve_pdos(own_pdos(id, cfg), &[], cfg.sync_pdos);
        Some(co)
    }

    /// The vehicle's own motion (an NMT stop waits for standstill).
    pub fn own_motion(&mut self, moving: bool) {
        if let Some(co) = &mut self.co {
            co.own_motion(moving);
        }
    }

    /// What the role heard of the train's motion in a frame stamped `k` (an NMT stop waits for
    /// standstill).
    pub fn heard_motion(&mut self, k: Tick, moving: bool) {
        if let Some(co) = &mut self.co {
            co.heard_motion(k, moving);
        }
    }

    /// PDOs pass: the node is operational (a role with no node-ID always is).
    pub fn pdos(&self) -> bool {
        self.co.as_ref().is_none_or(Slave::pdos)
    }

    /// The role falls silent from tick `k` on: it still hears the bus, and sends nothing, not
    /// even its safe state.
    pub fn silent_from(&mut self, k: Tick) {
        self.silent_from = Some(k);
    }

    /// The role is off the bus (hears and sends nothing) before tick `k`; it boots there.
    pub fn powered_from(&mut self, k: Tick) {
        self.powered_from = Some(k);
    }

    /// Whether the role is off the bus at tick `k`; the first tick on it powers it on.
    pub(super) fn off_at(&mut self, k: Tick) -> bool {
        match self.powered_from {
            Some(p) if k < p => true,
            Some(p) => {
                self.live.power_on(p);
                self.powered_from = None;
                false
            }
            None => false,
        }
    }

    /// Whether the role never came on the bus.
    pub(super) fn never_on(&self) -> bool {
        self.powered_from.is_some()
    }

    /// Whether a frame handed at tick `k` finds the role off the bus.
    pub(super) fn off_for(&self, k: Tick) -> bool {
        self.powered_from.is_some_and(|p| k < p)
    }

    /// The tick the role falls silent from, if it does.
    pub fn silence(&self) -> Option<Tick> {
        self.silent_from
    }

    pub(super) fn silent_at(&mut self, k: Tick) -> bool {
        self.silenced |= self.silent_from.is_some_and(|s| k >= s);
        self.silenced
    }

    /// Node time of tick `k`, s.
    pub fn t_of(&self, k: Tick) -> f64 {
        k.0 as f64 * self.tick_s
    }

    /// Records a state change at tick `k`.
    pub fn event(&mut self, k: Tick, cause: Cause) {
        if let (Some(co), Some(e)) = (&mut self.co, Emcy::of(&cause)) {
            co.emergency(e);
        }
        self.events.push(RoleEvent {
            k,
            t_s: self.t_of(k),
            role: self.id,
            cause,
        });
    }

    /// Sends the heartbeat if one fell due in the ticks `passed` up to `k`.
    pub fn heartbeat(
        &mut self,
        k: Tick,
        passed: Passed,
        state: super::NodeState,
        faults: u16,
        out: &mut dyn FnMut(Frame),
    ) {
        if let Some(hb) = &self.hb
            && hb.due(k, passed)
        {
            out(hb.frame(state, faults | self.pending, &mut self.tx));
            self.pending = 0;
        }
    }

    /// A late tick sends once what fell due while it was late; the alive counters skip the
    /// frames that were not sent, one a missed cycle of each message.
    pub(super) fn skip_missed(&mut self, k: Tick, passed: Passed) {
        let tick_us = self.tick_us();
        self.tx.catch_up(|m| {
            super::heartbeat::Cadence::of(m, tick_us)
                .count(k, passed)
                .saturating_sub(1)
        });
    }

    /// The SAFE_STATE heartbeat, at once.
    pub fn safe_heartbeat(&mut self, faults: u16, out: &mut dyn FnMut(Frame)) {
        if let Some(hb) = &self.hb {
            out(hb.frame(super::NodeState::SafeState, faults, &mut self.tx));
        }
    }

    /// The reaction to a bus-off: hold BUS_ERROR (and so DEGRADED) in the heartbeat, and say when.
    pub fn bus_off(&mut self, k: Tick) {
        if let Some(hb) = &mut self.hb {
            hb.flag(fault_bits::BUS_ERROR);
        }
        self.event(k, Cause::BusOff);
    }
}

/// The PDOs `id` sends in this train, whose signals its node serves as live values.
fn own_pdos(id: RoleId, cfg: &NodeConfig) -> Vec<&'static crate::wire::MessageDef> {
    use crate::wire::busload::is_active;
    crate::wire::MESSAGES
        .iter()
        .filter(|m| !super::canopen::cob::is_service(m.id) && m.family() != "DriverCommand")
        .filter(|m| is_active(m, &cfg.model.consist) || m.family() == "DriverCommandAuth")
        .filter(|m| super::keys::sender(m.id, &cfg.model) == Some(id))
        .collect()
}
