//! The report of a run, as the frames tell it: the stop, the trace, the timing and the counts.

use super::bus::PortStats;
use super::clock::LatencyStats;
use super::task::TaskReport;
use super::watching::Watching;
use crate::model::{Model, trace};
use crate::wire::e2e;

/// The run, as the frames tell it.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub consist: String,
    pub cars: usize,
    pub stopped: bool,
    pub shutdown: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
    /// Node time of the first BrakeCommand with a level (t = 0 of the trace).
    pub applied_at_s: Option<f64>,
    /// Node time at the end.
    pub node_time_s: f64,
    pub wall_s: f64,
    /// CPU (user + system) the run took, s.
    pub cpu_s: f64,
    /// The process's resident memory at the start and at the end of the run, kB.
    pub rss_kb: (u64, u64),
    /// What `--inject` put on the bus, and the error and 29-bit frames it could not.
    pub injected: super::inject::InjectStats,
    /// Columns as `simulate --csv`; one row per VehicleMotion frame from the application on.
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub latency: LatencyStats,
    pub ports: PortStats,
    pub monitor: PortStats,
    pub e2e: e2e::Counts,
    pub tasks: Vec<TaskReport>,
    /// Role ticks missed (handled late, in a catch-up), over every role.
    pub missed_ticks: u64,
    /// Role ticks woken later than half a period.
    pub late_ticks: u64,
    /// Role ticks in all.
    pub role_ticks: u64,
    /// The frames of `RunOptions::keep_ids`, with their node times.
    pub kept: Vec<(f64, crate::wire::frame::Frame)>,
    /// Injected frames of a sender that runs here acted on, by any role or by the report's
    /// monitor, from the virtual bus's ledger of who sent what; must be zero. `None` on a real
    /// bus, which does not know who sent a frame.
    pub forged_acted: Option<u64>,
    /// The IDs the bus carried foreign frames on, as the monitor saw them.
    pub intrusions: Vec<crate::node::Intrusion>,
}

impl RunReport {
    /// Every role's events, in time order.
    pub fn events(&self) -> Vec<crate::node::RoleEvent> {
        let mut all: Vec<_> = self
            .tasks
            .iter()
            .flat_map(|t| t.role.events.iter().cloned())
            .collect();
        all.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        all
    }

    /// The lines that say which IDs carried foreign frames, and whether any forged one was
    /// acted on.
    pub fn intrusion_lines(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .intrusions
            .iter()
            .map(|i| {
                format!(
                    "foreign frames on {:#05x} {}: {} from {:.3} s to {:.3} s (a MAC that fails, stale or replayed, or not of the message's length; none acted on unless said below)",
                    i.id, i.message, i.frames, i.since_s, i.last_s
                )
            })
            .collect();
        let i = self.injected;
        if i.error_frames + i.extended > 0 {
            out.push(format!(
                "inject: {} frames sent; not carried by a bus of 11-bit data frames, counted: {} error frames, {} 29-bit frames",
                i.sent, i.error_frames, i.extended
            ));
        }
        match self.forged_acted {
            Some(0) => {}
            Some(n) => out.push(format!(
                "FORGED FRAMES ACTED ON: {n} (roles and report together)"
            )),
            None => out.push(
                "forged frames acted on: unknown (a real bus does not say who sent a frame; the MAC and freshness checks are in the E2E line)"
                    .into(),
            ),
        }
        out
    }

    /// Whether every role handled every tick on time (no tick missed).
    pub fn kept_real_time(&self) -> bool {
        self.missed_ticks == 0
    }

    /// The one line that says this run did not keep real time, if it did not.
    pub fn realtime_warning(&self) -> Option<String> {
        if self.kept_real_time() {
            return None;
        }
        let all = self.role_ticks + self.missed_ticks;
        Some(format!(
            "WARNING: THIS RUN DID NOT KEEP REAL TIME: {} of {all} role ticks missed ({:.2} %), {} woken late by more than half a tick; the roles caught up, but a rig's unit would have been answered late",
            self.missed_ticks,
            100.0 * self.missed_ticks as f64 / all.max(1) as f64,
            self.late_ticks
        ))
    }
}

/// The run's report from the watcher's view of the bus and every task's own report.
pub(super) fn assemble(
    model: &Model,
    w: Watching,
    tasks: Vec<TaskReport>,
    wall_s: f64,
) -> RunReport {
    let mut latency = LatencyStats::default();
    let mut ports = PortStats::default();
    let mut e2e_total = e2e::Counts::default();
    for t in &tasks {
        latency.merge(&t.latency);
        ports.add(&t.port);
        e2e_total.merge(&t.role.e2e);
    }
    let applied_at_s = w.mon.applied_at();
    let (stopped, stop_time_s, stop_distance_m) = match w.mon.standstill_at() {
        Some((t, x)) => (true, t - applied_at_s.unwrap_or(0.0), x),
        None => {
            let last = w.mon.rows().last();
            let at = |i: usize| last.and_then(|r| r.get(i)).copied().unwrap_or(0.0);
            (false, at(trace::col::T), at(trace::col::X))
        }
    };
    let cars = model.consist.cars();
    let intrusions = w.mon.intrusions();
    // A train formed on the bus is the one the CCU formed last.
    let mut formed = (tasks.iter().flat_map(|t| &t.role.events)).filter_map(|e| match &e.cause {
        crate::node::Cause::TrainFormed { consist, .. } => Some(consist.clone()),
        _ => None,
    });
    RunReport {
        consist: formed
            .next_back()
            .unwrap_or_else(|| model.consist.to_string()),
        cars,
        stopped,
        shutdown: w.shutdown,
        stop_distance_m,
        stop_time_s,
        applied_at_s,
        node_time_s: w.node_time,
        wall_s,
        cpu_s: 0.0,
        rss_kb: (0, 0),
        injected: Default::default(),
        columns: trace::columns(cars),
        rows: w.mon.into_rows(),
        missed_ticks: latency.missed,
        late_ticks: latency.late,
        role_ticks: tasks.iter().map(|t| t.ticks).sum(),
        latency,
        ports,
        monitor: w.port.stats,
        e2e: e2e_total,
        forged_acted: None,
        intrusions,
        tasks,
        kept: w.kept,
    }
}
