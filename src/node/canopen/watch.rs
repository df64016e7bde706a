//! What the CCU hears of the other nodes' CANopen services: each node's NMT state (its
//! heartbeat) and its emergencies. CiA 301 authenticates neither, so nothing here steers the
//! brake: the roles' reactions come from the authenticated PDOs (NodeStatus, the commands).
//! The report gives what was heard, as heard.

use super::cob;
use super::nmt::State;
use crate::node::role::Tick;
use serde::Serialize;

/// One watched node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WatchedNode {
    pub node: u8,
    /// Its NMT state as its last heartbeat gave it (none heard: null).
    pub state: Option<State>,
    /// Boot-up messages heard.
    pub boot_ups: u64,
    /// Emergencies heard, the last one's code, and the tick of the first.
    pub emergencies: u64,
    pub last_emcy: Option<u16>,
    #[serde(skip)]
    pub first_emcy: Option<Tick>,
    /// The stamp of its last heartbeat (or boot-up).
    #[serde(skip)]
    pub last_at: Option<Tick>,
}

/// The watched nodes, fixed at the start (a tick does not allocate).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeWatch {
    pub nodes: Vec<WatchedNode>,
}

impl NodeWatch {
    pub fn of(nodes: impl Iterator<Item = u8>) -> Self {
        Self {
            nodes: nodes
                .map(|node| WatchedNode {
                    node,
                    state: None,
                    boot_ups: 0,
                    emergencies: 0,
                    last_emcy: None,
                    first_emcy: None,
                    last_at: None,
                })
                .collect(),
        }
    }

    /// The COB-IDs heard: each node's heartbeat and EMCY.
    pub fn ids(&self, out: &mut Vec<u32>) {
        for h in &self.nodes {
            out.push(cob::heartbeat(u32::from(h.node)));
            out.push(cob::emcy(h.node));
        }
    }

    /// A frame on `id`; whether it was a watched node's heartbeat or EMCY. A boot-up gives
    /// its node, for the master to start.
    pub fn on_frame(&mut self, id: u32, data: &[u8], at: Tick) -> Option<Option<u8>> {
        let h = self
            .nodes
            .iter_mut()
            .find(|h| cob::heartbeat(u32::from(h.node)) == id || cob::emcy(h.node) == id)?;
        if id == cob::emcy(h.node) {
            h.emergencies = h.emergencies.saturating_add(1);
            h.last_emcy = data.get(..2).map(|c| u16::from_le_bytes([c[0], c[1]]));
            h.first_emcy.get_or_insert(at);
            return Some(None);
        }
        let Some(&b) = data.first().filter(|_| data.len() == 1) else {
            return Some(None);
        };
        h.state = State::of_heartbeat(b);
        h.last_at = Some(at);
        if h.state == Some(State::Initialising) {
            h.boot_ups = h.boot_ups.saturating_add(1);
            return Some(Some(h.node));
        }
        Some(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_boot_up_is_counted_and_given_a_heartbeat_sets_the_state_and_an_emcy_is_kept() {
        let mut w = NodeWatch::of([2u8, 16].into_iter());
        let hb = |n| cob::heartbeat(n);
        assert_eq!(w.on_frame(hb(16), &[0], Tick(1)), Some(Some(16)));
        assert_eq!(w.on_frame(hb(16), &[0x7F], Tick(2)), Some(None));
        assert_eq!(w.nodes[1].state, Some(State::PreOperational));
        assert_eq!(w.on_frame(hb(16), &[0x05, 0], Tick(3)), Some(None));
        assert_eq!(
            w.nodes[1].state,
            Some(State::PreOperational),
            "not a heartbeat"
        );
        assert_eq!(
            w.on_frame(cob::emcy(2), &[0x50, 0x81, 0x11, 0, 0, 0, 0, 0], Tick(4)),
            Some(None)
        );
        assert_eq!(w.nodes[0].last_emcy, Some(0x8150));
        assert_eq!(
            (w.nodes[0].emergencies, w.nodes[0].first_emcy),
            (1, Some(Tick(4)))
        );
        assert_eq!(w.on_frame(hb(17), &[0], Tick(5)), None, "not watched");
        assert_eq!(w.nodes[1].boot_ups, 1);
        let mut ids = Vec::new();
        w.ids(&mut ids);
        assert_eq!(ids, vec![hb(2), cob::emcy(2), hb(16), cob::emcy(16)]);
    }
}
