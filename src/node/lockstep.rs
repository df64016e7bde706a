//! The roles wired together with no runtime: tick k hands every role the frames the others sent
//! at tick k−1 (a role does not hear itself), then steps it. It is the virtual bus's rule, so a
//! role's unit tests and the no-allocation test drive the roles as a run does, and frames can be
//! dropped or forged on the way, and a role can miss ticks: its frames wait for it, as in a
//! socket's queue, and its next tick catches up.

use super::handover::{Handover, Inlet, Stamping};
use super::role::{Role, Tick};
use crate::wire::frame::Frame;
use std::collections::VecDeque;

/// The tick the lockstep bus stamps its frames' bus time with, µs (the roles here run at it).
pub const LOCKSTEP_TICK_US: u64 = 10_000;

/// A frame on the lockstep bus, with the index of the role that sent it (`None`: injected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sent {
    pub from: Option<usize>,
    pub frame: Frame,
}

/// A role's frames not yet handed over (it missed ticks), and the injected ones it acted on.
struct Backlog {
    frames: VecDeque<(u64, Frame, Option<usize>)>,
    injected_acted: u64,
}

impl Inlet for Backlog {
    type Token = Option<usize>;
    fn next(&mut self) -> Option<(u64, Frame, Option<usize>)> {
        self.frames.pop_front()
    }
    fn acted(&mut self, from: Option<usize>) {
        self.injected_acted += u64::from(from.is_none());
    }
}

pub struct Lockstep {
    pub roles: Vec<Box<dyn Role>>,
    k: u64,
    bus: Vec<Sent>,
    next: Vec<Sent>,
    backlogs: Vec<Backlog>,
    handovers: Vec<Handover<Option<usize>>>,
}

impl Lockstep {
    pub fn new(roles: Vec<Box<dyn Role>>) -> Self {
        let backlogs = roles
            .iter()
            .map(|_| Backlog {
                frames: VecDeque::with_capacity(4096),
                injected_acted: 0,
            })
            .collect();
        let stamping = Stamping::sender_ticks(LOCKSTEP_TICK_US);
        Self {
            handovers: roles.iter().map(|_| Handover::new(stamping)).collect(),
            roles,
            k: 0,
            bus: Vec::with_capacity(1024),
            next: Vec::with_capacity(1024),
            backlogs,
        }
    }

    /// The last tick stepped.
    pub fn tick(&self) -> Tick {
        Tick(self.k)
    }

    /// The frames sent at the last tick, in bus order.
    pub fn frames(&self) -> &[Sent] {
        &self.bus
    }

    /// Puts a frame on the bus as if sent at the last tick: every role gets it at the next.
    pub fn inject(&mut self, frame: Frame) {
        self.bus.push(Sent { from: None, frame });
    }

    /// The injected frames role `i` acted on (the lockstep bus knows who sent what). Every
    /// injected frame counts, whoever's ID it carries: a run's ledger counts only the IDs of
    /// senders that run (`shell::instruments`), and the roles' tests inject only those.
    pub fn injected_acted(&self, i: usize) -> u64 {
        self.backlogs.get(i).map_or(0, |q| q.injected_acted)
    }

    /// One tick. `keep(to, &sent)` may drop a frame on its way to a role; a role for which
    /// `awake(role)` is false misses this tick.
    pub fn step_where(
        &mut self,
        mut awake: impl FnMut(usize) -> bool,
        mut keep: impl FnMut(usize, &Sent) -> bool,
    ) {
        self.k += 1;
        let k = Tick(self.k);
        let sent_us = (self.k - 1) * LOCKSTEP_TICK_US;
        for (i, q) in self.backlogs.iter_mut().enumerate() {
            for s in self.bus.iter().filter(|s| s.from != Some(i)) {
                if keep(i, s) {
                    q.frames.push_back((sent_us, s.frame, s.from));
                }
            }
        }
        self.next.clear();
        let each = self.roles.iter_mut().zip(&mut self.backlogs);
        for (i, ((r, q), h)) in each.zip(&mut self.handovers).enumerate() {
            if !awake(i) {
                continue;
            }
            let next = &mut self.next;
            h.tick(r.as_mut(), k, q, &mut |frame| {
                next.push(Sent {
                    from: Some(i),
                    frame,
                })
            });
        }
        std::mem::swap(&mut self.bus, &mut self.next);
    }

    /// One tick. `keep(to, &sent)` may drop a frame on its way to a role.
    pub fn step_with(&mut self, keep: impl FnMut(usize, &Sent) -> bool) {
        self.step_where(|_| true, keep);
    }

    pub fn step(&mut self) {
        self.step_with(|_, _| true);
    }

    /// Steps `n` ticks.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }
}

/// What the roles' unit tests share: the paper's train, its roles, and frames read back.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::config::Params;
    use crate::node::NodeConfig;
    use crate::node::plan::{Plan, RoleSet};
    use crate::node::scenario::Scenario;
    use crate::wire::MessageDef;
    use crate::wire::frame;
    use std::sync::Arc;

    /// paper-tm-mmt (TM+MMT) at a 10 ms tick from 300 km/h; each node starts itself, so that
    /// a role on its own runs.
    pub fn config() -> NodeConfig {
        let model = Arc::new(Params::default().model().expect("the default model"));
        NodeConfig {
            nmt: crate::node::canopen::slave::Startup::SelfStart,
            ..NodeConfig::new(model, 0.01, 300.0)
        }
    }

    /// The roles of `roles` for a scenario, in the plan's order.
    pub fn bus(cfg: &NodeConfig, roles: RoleSet, scenario: Scenario) -> Lockstep {
        let plan = Plan {
            roles,
            units: None,
            scenario,
            faults: Vec::new(),
            train: Default::default(),
        };
        Lockstep::new(plan.build(cfg).expect("the roles build"))
    }

    /// `f` as its sender signs it for the lockstep bus's next delivery (stamped at the last
    /// tick, [`Lockstep::inject`]): a test that injects frames of a role it does not run.
    pub fn signed(cfg: &NodeConfig, bus: &Lockstep, f: Frame) -> Frame {
        sign_at(cfg, bus.tick().0, f)
    }

    /// `f` as its sender signs it at tick `k`.
    pub fn sign_at(cfg: &NodeConfig, k: u64, mut f: Frame) -> Frame {
        if let (Some(m), Some(sender)) = (
            MessageDef::by_id(f.id),
            crate::node::keys::sender(f.id, &cfg.model),
        ) {
            cfg.auth.of(sender).sign(m, cfg.auth.fresh, k, &mut f);
        }
        f
    }

    /// The values of the last frame of ID `id` sent at the last tick.
    pub fn last(bus: &Lockstep, id: u32) -> Option<[f64; 8]> {
        let msg = MessageDef::by_id(id)?;
        let s = bus.frames().iter().rev().find(|s| s.frame.id == id)?;
        frame::values(msg, &s.frame)
    }
}
