//! The test bench's instruments on one [`Tap`], part of the I/O shell: EN 50159's man in the
//! middle (`harness::threat`), the seeded order of a tick's senders (`arbiter`), the stalls and
//! missed ticks of a late host, and the ledger of injections: which ports inject (the capture
//! and babblers' port, and the man in the middle), and which of their frames a receiver acted
//! on where the frame's sender runs here. An injected frame of a sender that does not run here
//! (a desk log replayed as the rig's desk) is an input, not a forgery.

use super::arbiter::Stage;
use super::bus::{Origin, Stamped};
use super::tap::{SharedTap, TAP_ORIGIN, Tap};
use super::task::TaskReport;
use crate::config::run::RunOptions;
use crate::harness::lateness::Lateness;
use crate::harness::threat::Attacker;
use crate::node::{NodeConfig, Role, RoleId, Tick};

/// Every instrument a run asked for.
#[derive(Debug, Default)]
pub(super) struct Instruments {
    pub(super) attacker: Option<Attacker>,
    pub(super) shuffle: Option<Stage>,
    /// Each role slot's lateness.
    pub(super) late: Vec<Lateness>,
    /// The bus ports whose frames are injections.
    pub(super) injectors: Vec<usize>,
    /// By CAN ID: its sender runs here (an injection of it acted on is a forgery).
    pub(super) runs_here: Vec<bool>,
    /// By bus port: the forged frames its reader acted on.
    forged: Vec<(usize, u64)>,
}

impl Instruments {
    fn injected(&self, from: usize) -> bool {
        from == TAP_ORIGIN || self.injectors.contains(&from)
    }

    fn put(stage: &mut Option<Stage>, s: Stamped, put: &mut dyn FnMut(Stamped)) {
        match stage {
            Some(st) => st.hold(s, put),
            None => put(s),
        }
    }
}

impl Tap for Instruments {
    fn sent(&mut self, s: Stamped, put: &mut dyn FnMut(Stamped)) {
        let injected = self.injected(s.from);
        let Some(a) = &mut self.attacker else {
            return Self::put(&mut self.shuffle, s, put);
        };
        for &(t_us, frame, made) in a.on_send(crate::wire::us_of(s.t_s), s.frame, injected) {
            // What the man in the middle made comes from no port: its sender hears it too.
            let from = if made && !injected {
                TAP_ORIGIN
            } else {
                s.from
            };
            let t_s = t_us as f64 / 1e6;
            Self::put(&mut self.shuffle, Stamped { t_s, frame, from }, put);
        }
    }

    fn release(&mut self, now_s: Option<f64>, put: &mut dyn FnMut(Stamped)) {
        if let Some(st) = &mut self.shuffle {
            st.release_before(now_s, put);
        }
    }

    fn wakes(&mut self, slot: usize, k: Tick) -> bool {
        self.late.get_mut(slot).is_none_or(|l| !l.misses(k))
    }

    fn acted(&mut self, port: usize, o: Origin) {
        let spoken_for = self.runs_here.get(o.id as usize) == Some(&true);
        if !(spoken_for && self.injected(o.from)) {
            return;
        }
        match self.forged.iter_mut().find(|(p, _)| *p == port) {
            Some((_, n)) => *n += 1,
            None => self.forged.push((port, 1)),
        }
    }

    fn injected_acted_in_all(&self) -> u64 {
        self.forged.iter().map(|(_, n)| n).sum()
    }

    fn injected_acted(&self, port: usize) -> u64 {
        self.forged
            .iter()
            .find(|(p, _)| *p == port)
            .map_or(0, |(_, n)| *n)
    }
}

/// The instruments a run asks for, on one tap: `None` if it asks for none. The roles'
/// lateness is by slot, the injections are judged against the IDs the roles send.
pub(super) fn instruments(
    cfg: &NodeConfig,
    opts: &RunOptions,
    roles: &[Box<dyn Role>],
) -> Option<Instruments> {
    let h = &opts.harness;
    let mut ins = Instruments::default();
    if let Some(a) = &h.attack {
        ins.attacker = Some(crate::harness::threat::Attacker::new(*a));
    }
    if let Some(seed) = h.shuffle_senders {
        ins.shuffle = Some(super::arbiter::Stage::new(seed, opts.tick_s));
    }
    let late: Vec<Lateness> = roles
        .iter()
        .enumerate()
        .map(|(i, r)| Lateness::of_role(cfg, r.id(), i as u64, &h.stalls, h.miss_ticks))
        .collect();
    let any_late = late
        .iter()
        .any(|l| !l.stalls.is_empty() || l.jitter.is_some());
    let injects = h.inject.is_some() || !h.babblers.is_empty();
    if ins.attacker.is_none() && ins.shuffle.is_none() && !any_late && !injects {
        return None;
    }
    ins.late = if any_late { late } else { Vec::new() };
    let ids: Vec<RoleId> = roles.iter().map(|r| r.id()).collect();
    let mut runs_here = vec![false; 0x800];
    for m in crate::wire::MESSAGES {
        let sender = crate::node::keys::sender(m.id, &cfg.model);
        if let (Some(x), Some(s)) = (runs_here.get_mut(m.id as usize), sender) {
            *x = ids.contains(&s);
        }
    }
    ins.runs_here = runs_here;
    Some(ins)
}

/// The injected frames of a sender that runs here that each task acted on, from the tap's
/// ledger (none injected: 0), set in each task's report; those of the whole run (the
/// monitor's among them). Unknown (`None`) on a real bus, which does not
/// know who sent a frame.
pub(super) fn ledger(
    opts: &RunOptions,
    tap: Option<&SharedTap>,
    tasks: &mut [TaskReport],
) -> Option<u64> {
    if !opts.bus.is_virtual() {
        return None;
    }
    let of = |port: Option<usize>| match (tap, port) {
        (Some(t), Some(p)) => t.lock().injected_acted(p),
        _ => 0,
    };
    for t in tasks.iter_mut() {
        t.forged_acted = Some(of(t.bus_id));
    }
    // The whole ledger: a task that failed has no port number to be counted by.
    Some(tap.map_or(0, |t| t.lock().injected_acted_in_all()))
}
