//! The nodes as their heartbeats show them: state, fault bits, the time since the last frame,
//! and which of the nodes the train needs are missing.

use super::BusView;
use crate::wire::{MessageDef, sig};

/// A heartbeat (NodeStatus), or the desk's DriverCommand, which has none.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeView {
    pub name: String,
    pub state: Option<&'static str>,
    pub fault_bits: u16,
    pub last_s: f64,
    pub frames: u64,
    pub cycle_s: f64,
    /// When it first went missing, if it did.
    pub lost_at: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Presence {
    Present,
    /// Silent for more than three cycles, since this time.
    Missing {
        since_s: f64,
    },
    /// Expected (the train has its unit or motor car) but never heard.
    NeverSeen,
}

/// Three cycles without a frame: what the node's own receivers call lost.
const LOST_CYCLES: f64 = 3.0;

fn node_name(msg: &MessageDef) -> String {
    if msg.id == sig::driver_command::FIRST_ID {
        return "desk".into();
    }
    msg.name
        .strip_prefix("NodeStatus_")
        .unwrap_or(msg.name)
        .to_string()
}

impl BusView {
    pub(super) fn seen_node(&mut self, t: f64, id: u32, state: Option<&'static str>, bits: u16) {
        let Some(msg) = MessageDef::by_id(id) else {
            return;
        };
        let n = self.nodes.entry(id).or_insert_with(|| NodeView {
            name: node_name(msg),
            state: None,
            fault_bits: 0,
            last_s: t,
            frames: 0,
            cycle_s: f64::from(msg.cycle_ms) / 1000.0,
            lost_at: None,
        });
        n.frames += 1;
        n.last_s = t;
        n.lost_at = None;
        if state.is_some() {
            let was = n.state;
            let lost = crate::node::heartbeat::fault_bits::COMMAND_LOST;
            let newly_latched = bits & lost != 0 && n.fault_bits & lost == 0;
            n.state = state;
            n.fault_bits = bits;
            if newly_latched {
                let what = format!("{}: BrakeCommand lost, EB latched there", n.name);
                self.mark(t, what);
                return;
            }
            if state == Some("FAULT") && was != Some("FAULT") {
                let what = format!("{} FAULT", n.name);
                self.mark(t, what);
            }
        }
    }

    /// A CANopen heartbeat (`id`): its node's NMT state, by the node's NodeStatus ID (the
    /// desk's by its DriverCommand's). Its presence stays NodeStatus's, which is authenticated.
    pub(super) fn seen_heartbeat(&mut self, id: u32, nmt: Option<&'static str>) {
        let Some(node) = id.checked_sub(sig::heartbeat::CCU_ID - 1) else {
            return;
        };
        let key = if id == sig::heartbeat::DESK_ID {
            sig::driver_command::FIRST_ID
        } else {
            sig::node_status::CCU_ID - 1 + node
        };
        match nmt {
            Some(s) => self.nmt.insert(key, s),
            None => self.nmt.remove(&key),
        };
    }

    /// Whether a node is heard, and since when it is not. Also marks a node that went missing.
    pub fn presence(&mut self, id: u32) -> Presence {
        let now = self.now;
        let Some(n) = self.nodes.get_mut(&id) else {
            return Presence::NeverSeen;
        };
        if now - n.last_s <= LOST_CYCLES * n.cycle_s {
            return Presence::Present;
        }
        let since_s = n.last_s;
        if n.lost_at.is_none() {
            n.lost_at = Some(since_s);
            let what = format!("{} missing", n.name);
            self.mark(since_s, what);
        }
        Presence::Missing { since_s }
    }

    /// The nodes this train needs: the desk, the CCU, the vehicle, an EBCU a unit and a TCU a
    /// motor car, by ID.
    pub fn expected_nodes(&self) -> Vec<u32> {
        use sig::node_status as ns;
        let mut ids = vec![sig::driver_command::FIRST_ID, ns::CCU_ID, ns::VEHICLE_ID];
        let mut units: Vec<usize> = self.cars.iter().flatten().map(|c| c.unit).collect();
        units.sort_unstable();
        units.dedup();
        ids.extend(
            units
                .iter()
                .filter_map(|u| ns::EBCU_IDS.get(u.wrapping_sub(1))),
        );
        for (i, c) in self.cars.iter().enumerate() {
            if c.as_ref().is_some_and(|c| c.motor)
                && let Some(id) = ns::TCU_IDS.get(i)
            {
                ids.push(*id);
            }
        }
        for id in self.nodes.keys() {
            if !ids.contains(id) {
                ids.push(*id);
            }
        }
        ids
    }

    /// A node's name for an expected ID that was never heard.
    pub fn node_label(id: u32) -> String {
        MessageDef::by_id(id).map_or_else(|| format!("0x{id:03X}"), node_name)
    }

    /// Why EB is latched, as the bus shows it.
    pub(super) fn eb_why(&mut self) -> &'static str {
        if self.command.handle == Some("EB") {
            "handle at EB"
        } else if !self.command.loop_closed && self.command.handle.is_some() {
            "emergency loop open"
        } else if self.presence(sig::driver_command::FIRST_ID) != Presence::Present {
            "desk lost"
        } else {
            "CCU's own reaction"
        }
    }

    /// Why EB is latched now, or the EBCUs' own latch when the CCU is lost.
    pub fn eb_reason(&mut self) -> Option<String> {
        use sig::node_status as ns;
        let ccu = self.presence(ns::CCU_ID);
        let local = self.nodes.iter().any(|(id, n)| {
            ns::EBCU_IDS.contains(id)
                && n.fault_bits & crate::node::heartbeat::fault_bits::COMMAND_LOST != 0
        });
        if matches!(ccu, Presence::Missing { .. }) && local {
            return Some("EBCUs' own latch: BrakeCommand lost (CCU missing)".into());
        }
        if self.command.eb_latched {
            return Some(self.eb_why().to_string());
        }
        None
    }
}
