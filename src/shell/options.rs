//! How to run the node: the bus, the clock, the plan of roles, the timeouts and the outputs.

use super::clock::ClockKind;
use crate::node::keys::Keys;
use crate::node::plan::{Plan, RoleSet, StallSpec};
use crate::node::role::{DEFAULT_MAX_LOST, DEFAULT_TIMEOUT_TICKS};
use crate::node::scenario::Scenario;
use crate::wire::babble::BabbleSpec;
use crate::wire::threat::Attack;
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub enum BusChoice {
    Virtual,
    Iface(String),
}

/// `--inject`: the capture, and the time of its first frame, µs.
#[derive(Debug, Clone, PartialEq)]
pub struct InjectLog {
    pub path: PathBuf,
    pub t0_us: u64,
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    pub bus: BusChoice,
    pub plan: Plan,
    pub tick_s: f64,
    pub clock: ClockKind,
    pub v0_kmh: f64,
    pub t_max_s: f64,
    /// How long to keep running after standstill, s.
    pub hold_s: f64,
    /// A capture whose frames go on the bus at their log times, counted from `t0_us`, as
    /// canplayer would; read as the run goes, so that memory stays flat for any size.
    pub inject: Option<InjectLog>,
    /// Babbling idiots: seeded random data on an ID at a rate (`--babble`).
    pub babblers: Vec<BabbleSpec>,
    pub babble_seed: u64,
    /// A man in the middle on the virtual bus (the threat campaign).
    pub attack: Option<Attack>,
    /// Captures of every frame on the bus, each in the format of its extension.
    pub captures: Vec<PathBuf>,
    /// The interface name written in the candump log.
    pub log_iface: String,
    pub timeout_ticks: u32,
    pub max_lost: u8,
    pub tcu_time_constant_s: f64,
    /// Real clock only: run the tick threads SCHED_FIFO at this priority, memory locked.
    pub rt_priority: Option<i32>,
    /// Roles that miss their ticks for a while (`--stall`).
    pub stalls: Vec<StallSpec>,
    /// Every role misses ticks at random: (probability, seed) (`--miss-ticks`).
    pub miss_ticks: Option<(f64, u64)>,
    /// Refuse a run in which any tick was missed (`--require-realtime`).
    pub require_realtime: bool,
    /// Real clock: one timer for the process, its ticks handed to every role's task, instead of
    /// one timer a role (`--tick-source shared`).
    pub shared_tick: bool,
    /// The real clock: every role ticks on the bus's SYNC frames (`--tick-source sync`).
    pub sync_tick: bool,
    /// The CCU's producer puts the SYNC on the bus (`--sync ccu`), not a rig (`--sync rig`).
    pub sync_by_ccu: bool,
    /// SocketCAN: one socket for the process, read for every role (`--sockets shared`), not a
    /// socket a role.
    pub shared_socket: bool,
    /// Virtual bus: each tick's frames in a seeded order of their senders (`--shuffle-senders`).
    pub shuffle_senders: Option<u64>,
    /// Real clock: the roles' timers spread over the tick (role i of n at i/n of it) instead of
    /// all at its start (`--phases staggered`).
    pub staggered: bool,
    /// Who starts the CANopen nodes (`--nmt`).
    pub nmt: crate::node::canopen::slave::Startup,
    /// Real clock: the runtime's worker threads (`--workers`).
    pub workers: usize,
    /// Keep every frame of these IDs seen on the bus, with its node time, for the report
    /// (what a scenario's expectations are judged on).
    pub keep_ids: Vec<u32>,
    /// The senders' keys (`--key-file`; the built-in demo key without one).
    pub keys: Keys,
    /// The session in every frame's MAC (`--session`): drawn at start-up on the virtual clock,
    /// 0 on the real one (whose ticks are on the Unix time's grid) unless given.
    pub session: Option<u64>,
}

impl RunOptions {
    /// Every role on the virtual bus and clock, the node's defaults, a scenario from t = 0.
    pub fn virtual_run(scenario: Scenario, tick_s: f64, v0_kmh: f64, t_max_s: f64) -> Self {
        Self {
            bus: BusChoice::Virtual,
            plan: Plan {
                roles: RoleSet::ALL,
                units: None,
                scenario,
                faults: Vec::new(),
                train: Default::default(),
            },
            tick_s,
            clock: ClockKind::Virtual,
            v0_kmh,
            t_max_s,
            hold_s: 0.5,
            inject: None,
            babblers: Vec::new(),
            babble_seed: 1,
            attack: None,
            captures: Vec::new(),
            log_iface: "vcan0".into(),
            timeout_ticks: DEFAULT_TIMEOUT_TICKS,
            max_lost: DEFAULT_MAX_LOST,
            tcu_time_constant_s: 0.0,
            rt_priority: None,
            stalls: Vec::new(),
            miss_ticks: None,
            require_realtime: false,
            shared_tick: false,
            sync_tick: false,
            sync_by_ccu: true,
            shared_socket: true,
            shuffle_senders: None,
            staggered: false,
            nmt: Default::default(),
            workers: 1,
            keep_ids: Vec::new(),
            keys: Keys::demo(),
            session: None,
        }
    }
}
