//! The CCU of a train formed on the bus (`--consist auto`): it hears every slot's node from
//! the start, expects only the formed train's, and reports each formation as an event.

use super::forming::{self, Forming, TrainNews};
use super::{Ccu, Watch};
use crate::node::Cause;
use crate::node::canopen::slave::Startup;
use crate::node::role::{NodeConfig, NodeError, Received, RoleId, Tick};
use crate::node::watched::State;
use crate::wire::sig;

/// A train forms once nothing new was heard for this long, s: units a rig powers on within
/// it form one train, not several (separate processes take a few hundred ms to start).
const SETTLE_S: f64 = 1.0;
/// Heartbeat periods missed before a node counts as gone.
const MISSED_HEARTBEATS: u64 = 3;

impl Ccu {
    /// The CCU of a train still to form: it watches every unit and car slot's node, expects
    /// none until the train forms, and starts the train's nodes itself.
    pub fn forming(cfg: &NodeConfig) -> Result<Self, NodeError> {
        let mut ccu = Self::new(cfg)?;
        let mut all = vec![RoleId::Vehicle];
        all.extend((1..=sig::unit_brake_command::IDS.len()).map(RoleId::Ebcu));
        all.extend((1..=sig::electric_brake_feedback::IDS.len()).map(RoleId::Tcu));
        ccu.nodes = (all.into_iter())
            .map(|node| Watch::of(node, cfg, false))
            .collect::<Result<_, NodeError>>()?;
        let hb = u64::from(crate::node::canopen::slave::heartbeat_ms());
        let hb_ticks = cfg.cycle_ticks(u32::try_from(hb).unwrap_or(u32::MAX));
        let settle = cfg.tick_at(SETTLE_S).0.max(2 * hb_ticks);
        let silence = MISSED_HEARTBEATS * hb_ticks;
        let timeout = cfg.cycle_ticks(100).max(5);
        let starts = cfg.nmt == Startup::Master;
        ccu.forming = Some(Box::new(Forming::new(settle, silence, timeout, starts)));
        if let Some(co) = &mut ccu.core.co {
            co.watch(forming::watched());
            co.form_train(forming::servers());
        }
        Ok(ccu)
    }

    /// Whether the train stands, for a unit to join or leave: no motion heard yet (the vehicle
    /// waits to be started), or standstill.
    fn standing(&self) -> bool {
        self.motion.state() == State::NoData || self.standstill
    }

    /// An SDO response to the formation's client; whether it answered a request of ours.
    pub(super) fn on_sdo(&mut self, rx: &Received) -> bool {
        let standing = self.standing();
        let Some(f) = &mut self.forming else {
            return false;
        };
        let o = f.on_response(rx.frame.id, rx.frame.payload(), standing);
        if let Some(o) = o {
            self.formed(rx.k, o);
        }
        true
    }

    /// Tick `k` of the formation.
    pub(super) fn form(&mut self, k: Tick) {
        let standing = self.standing();
        let (Some(f), Some(co)) = (&mut self.forming, &mut self.core.co) else {
            return;
        };
        let watch = std::mem::take(&mut co.watch);
        let o = f.tick(k, (&watch, &self.core.live), standing, &mut |id, d| {
            co.send(id, d);
        });
        co.watch = watch;
        self.formed(k, o);
    }

    fn formed(&mut self, k: Tick, o: TrainNews) {
        match o {
            TrainNews::Quiet | TrainNews::Started => {}
            TrainNews::Formed(t) => {
                let ebcus: Vec<usize> = t.places.iter().map(|p| p.slot).collect();
                let tcus: Vec<usize> = t.tcus().map(|n| usize::from(n) - 31).collect();
                for n in &mut self.nodes {
                    let was = n.expected;
                    n.expected = match n.node {
                        RoleId::Vehicle => true,
                        RoleId::Ebcu(s) => ebcus.contains(&s),
                        RoleId::Tcu(c) => tcus.contains(&c),
                        _ => false,
                    };
                    if n.expected && !was {
                        n.from = k;
                    }
                }
                let consist = t.consist.to_string();
                self.core.event(
                    k,
                    Cause::TrainFormed {
                        consist,
                        nodes: t.nodes,
                    },
                );
            }
            TrainNews::Refused(why) => self.core.event(k, Cause::FormationRefused { why }),
            TrainNews::InMotion(node) => self.core.event(k, Cause::UnitChangedInMotion { node }),
        }
    }

    /// The train formed on the bus, if one is in force.
    pub fn formed_train(&self) -> Option<String> {
        self.forming
            .as_ref()
            .and_then(|f| f.train())
            .map(|t| t.consist.to_string())
    }
}
