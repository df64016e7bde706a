//! How to run the node: the bus, the clock, the plan of roles, the harness's instruments, what
//! to record, and the node's timeouts. The combinations are checked here, once
//! ([`RunOptions::checked`]); the shell runs only a [`Checked`] run and decides nothing of them.

use crate::harness::babble::BabbleSpec;
use crate::harness::lateness::StallSpec;
use crate::harness::threat::Attack;
use crate::node::canopen::slave::Startup;
use crate::node::keys::Keys;
use crate::node::plan::{Plan, RoleSet};
use crate::node::role::{DEFAULT_MAX_LOST, DEFAULT_TIMEOUT_TICKS};
use crate::node::scenario::Scenario;
use serde::Serialize;
use std::path::PathBuf;
use thiserror::Error;

/// The bus the roles' frames go on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BusChoice {
    /// In-process, lossless, ordered.
    Virtual,
    /// A SocketCAN interface, read through one socket for the process or a socket a role.
    Iface { name: String, sockets: Sockets },
}

impl BusChoice {
    pub fn is_virtual(&self) -> bool {
        matches!(self, BusChoice::Virtual)
    }
}

/// SocketCAN: one socket read for every role, or one a role (kernel-filtered).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sockets {
    Shared,
    PerRole,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    Real,
    Virtual,
}

/// Real clock: what a role's tick comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickSource {
    /// A timer a role.
    PerRole,
    /// One timer for the process, its ticks handed to every role's task.
    Shared,
    /// The bus's SYNC frames, sent by the CCU's producer or by a rig.
    Sync(SyncBy),
}

/// Who puts the SYNC on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SyncBy {
    Ccu,
    Rig,
}

/// Real clock: where in the tick each role's timer fires.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phases {
    /// Role i of n at i/n of the tick.
    Staggered,
    /// Every role at its start.
    Aligned,
}

/// What only the real clock uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealClock {
    pub ticks: TickSource,
    pub phases: Phases,
    /// The runtime's worker threads.
    pub workers: usize,
    /// SCHED_FIFO at this priority for the tick threads, memory locked.
    pub rt_priority: Option<i32>,
}

/// `--inject`: the capture, and the time of its first frame, µs.
#[derive(Debug, Clone, PartialEq)]
pub struct InjectLog {
    pub path: PathBuf,
    pub t0_us: u64,
}

/// The test harness's instruments: what is put on the bus or done to the roles besides the
/// plan's faults.
#[derive(Debug, Clone, Default)]
pub struct Harness {
    /// A capture whose frames go on the bus at their log times, counted from `t0_us`, as
    /// canplayer would; read as the run goes, so that memory stays flat for any size.
    pub inject: Option<InjectLog>,
    /// Babbling idiots: seeded random data on an ID at a rate (`--babble`).
    pub babblers: Vec<BabbleSpec>,
    pub babble_seed: u64,
    /// A man in the middle on the virtual bus (the threat campaign).
    pub attack: Option<Attack>,
    /// Roles that miss their ticks for a while (`--stall`).
    pub stalls: Vec<StallSpec>,
    /// Every role misses ticks at random: (probability, seed) (`--miss-ticks`).
    pub miss_ticks: Option<(f64, u64)>,
    /// Virtual bus: each tick's frames in a seeded order of their senders (`--shuffle-senders`).
    pub shuffle_senders: Option<u64>,
}

/// What the run keeps of the bus.
#[derive(Debug, Clone)]
pub struct Record {
    /// Captures of every frame on the bus, each in the format of its extension.
    pub captures: Vec<PathBuf>,
    /// The interface name written in the candump log.
    pub log_iface: String,
    /// Keep every frame of these IDs seen on the bus, with its node time, for the report
    /// (what a scenario's expectations are judged on).
    pub keep_ids: Vec<u32>,
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    pub bus: BusChoice,
    pub clock: ClockKind,
    pub real: RealClock,
    pub plan: Plan,
    pub tick_s: f64,
    pub v0_kmh: f64,
    pub t_max_s: f64,
    /// How long to keep running after standstill, s.
    pub hold_s: f64,
    pub harness: Harness,
    pub record: Record,
    pub timeout_ticks: u32,
    pub max_lost: u8,
    pub tcu_time_constant_s: f64,
    /// Who starts the CANopen nodes (`--nmt`).
    pub nmt: Startup,
    /// The senders' keys (`--key-file`; the built-in demo key without one).
    pub keys: Keys,
    /// The session in every frame's MAC (`--session`): drawn at start-up on the virtual clock,
    /// 0 on the real one (whose ticks are on the Unix time's grid) unless given.
    pub session: Option<u64>,
}

/// A combination of options that cannot run, named by the options.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Conflict {
    #[error(
        "--clock virtual runs faster than real time and needs --bus virtual; a real interface needs --clock real"
    )]
    VirtualClockOnInterface,
    #[error("--tick-source sync needs the real clock (--clock real)")]
    SyncOnVirtualClock,
    #[error("--sync ccu needs the CCU in --roles; with a rig's SYNC give --sync rig")]
    SyncWithoutCcu,
    #[error("--tick-source sync needs --sockets shared")]
    SyncThroughRoleSockets,
    #[error("{0}: it needs --bus virtual")]
    NeedsVirtualBus(&'static str),
    #[error("--rt-priority {0}: expected 1 to 99 (SCHED_FIFO's range)")]
    RtPriority(i32),
    #[error("--workers {0}: expected 1 to 64")]
    Workers(usize),
}

/// Options whose combination was checked: what the shell runs.
#[derive(Debug, Clone)]
pub struct Checked(RunOptions);

impl std::ops::Deref for Checked {
    type Target = RunOptions;
    fn deref(&self) -> &RunOptions {
        &self.0
    }
}

impl RunOptions {
    /// Every role on the virtual bus and clock, the node's defaults, a scenario from t = 0.
    pub fn virtual_run(scenario: Scenario, tick_s: f64, v0_kmh: f64, t_max_s: f64) -> Self {
        Self {
            bus: BusChoice::Virtual,
            clock: ClockKind::Virtual,
            real: RealClock {
                ticks: TickSource::PerRole,
                phases: Phases::Aligned,
                workers: 1,
                rt_priority: None,
            },
            plan: Plan {
                roles: RoleSet::ALL,
                units: None,
                scenario,
                faults: Vec::new(),
                train: Default::default(),
            },
            tick_s,
            v0_kmh,
            t_max_s,
            hold_s: 0.5,
            harness: Harness {
                babble_seed: 1,
                ..Default::default()
            },
            record: Record {
                captures: Vec::new(),
                log_iface: "vcan0".into(),
                keep_ids: Vec::new(),
            },
            timeout_ticks: DEFAULT_TIMEOUT_TICKS,
            max_lost: DEFAULT_MAX_LOST,
            tcu_time_constant_s: 0.0,
            nmt: Default::default(),
            keys: Keys::demo(),
            session: None,
        }
    }

    /// The run's ticks come from SYNC frames (on the real clock).
    pub fn sync_ticks(&self) -> bool {
        self.clock == ClockKind::Real && matches!(self.real.ticks, TickSource::Sync(_))
    }

    /// Checks what cannot run together: the virtual clock on a real bus; SYNC ticks on the
    /// virtual clock, from a CCU that is not here, or through a socket a role (which hears no
    /// frame of its own); the virtual bus's instruments on an interface.
    pub fn checked(self) -> Result<Checked, Conflict> {
        let on_iface = !self.bus.is_virtual();
        if self.clock == ClockKind::Virtual && on_iface {
            return Err(Conflict::VirtualClockOnInterface);
        }
        if let TickSource::Sync(by) = self.real.ticks {
            if self.clock == ClockKind::Virtual {
                return Err(Conflict::SyncOnVirtualClock);
            }
            if by == SyncBy::Ccu && !self.plan.roles.ccu {
                return Err(Conflict::SyncWithoutCcu);
            }
            if let BusChoice::Iface {
                sockets: Sockets::PerRole,
                ..
            } = self.bus
            {
                return Err(Conflict::SyncThroughRoleSockets);
            }
        }
        if on_iface && self.harness.attack.is_some() {
            let what = "a threat run stands in the middle of the virtual bus";
            return Err(Conflict::NeedsVirtualBus(what));
        }
        if on_iface && self.harness.shuffle_senders.is_some() {
            let what = "--shuffle-senders orders the virtual bus's frames";
            return Err(Conflict::NeedsVirtualBus(what));
        }
        if let Some(p) = self.real.rt_priority.filter(|p| !(1..=99).contains(p)) {
            return Err(Conflict::RtPriority(p));
        }
        if !(1..=64).contains(&self.real.workers) {
            return Err(Conflict::Workers(self.real.workers));
        }
        Ok(Checked(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> RunOptions {
        RunOptions::virtual_run(Scenario::emergency(10.0), 0.01, 100.0, 10.0)
    }

    fn iface(sockets: Sockets) -> BusChoice {
        BusChoice::Iface {
            name: "vcan0".into(),
            sockets,
        }
    }

    #[test]
    fn what_cannot_run_together_is_named() {
        let mut o = base();
        o.bus = iface(Sockets::Shared);
        assert_eq!(o.checked().err(), Some(Conflict::VirtualClockOnInterface));
        let mut o = base();
        o.real.ticks = TickSource::Sync(SyncBy::Ccu);
        assert_eq!(o.checked().err(), Some(Conflict::SyncOnVirtualClock));
        let mut o = base();
        (o.clock, o.real.ticks) = (ClockKind::Real, TickSource::Sync(SyncBy::Ccu));
        o.plan.roles.ccu = false;
        assert_eq!(o.checked().err(), Some(Conflict::SyncWithoutCcu));
        let mut o = base();
        (o.clock, o.real.ticks) = (ClockKind::Real, TickSource::Sync(SyncBy::Rig));
        o.bus = iface(Sockets::PerRole);
        assert_eq!(o.checked().err(), Some(Conflict::SyncThroughRoleSockets));
        let mut o = base();
        (o.clock, o.bus) = (ClockKind::Real, iface(Sockets::Shared));
        o.harness.shuffle_senders = Some(3);
        assert!(matches!(o.checked(), Err(Conflict::NeedsVirtualBus(_))));
        let mut o = base();
        o.real.workers = 0;
        assert_eq!(o.checked().err(), Some(Conflict::Workers(0)));
    }

    #[test]
    fn a_run_that_can_run_passes_unchanged() {
        let mut o = base();
        (o.clock, o.bus) = (ClockKind::Real, iface(Sockets::PerRole));
        let c = o.checked().map_err(|e| e.to_string());
        assert_eq!(c.map(|c| c.bus.clone()), Ok(iface(Sockets::PerRole)));
    }
}
