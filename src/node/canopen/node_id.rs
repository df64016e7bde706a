//! The node-ID map: one CANopen node (CiA 301: 1 to 127) a role.
//!
//! | role | node-ID |
//! | --- | --- |
//! | CCU | 1 |
//! | vehicle (the HIL stand-in) | 2 |
//! | driver's desk (the node's own) | 3 |
//! | EBCU of unit u (1-16) | 15 + u: 16-31 (0x10-0x1F) |
//! | TCU of car c (1-32) | 31 + c: 32-63 (0x20-0x3F) |
//!
//! 4-15 and 64-127 are left to a rig (its NMT master, an analyser, a configuration tool). The
//! blocks keep the heartbeats' identifiers of the node's earlier captures (0x710 is EBCU01's,
//! 0x720 TCU01's).

use crate::node::RoleId;
use thiserror::Error;

const EBCU_BASE: u8 = 15;
const TCU_BASE: u8 = 31;
const UNITS: usize = 16;
const CARS: usize = 32;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NodeIdError {
    #[error(
        "{role}: no CANopen node-ID; expected an EBCU of unit 1-{UNITS} or a TCU of car 1-{CARS}"
    )]
    OutOfRange { role: RoleId },
}

/// The CANopen node-ID of `role`.
pub fn node_id(role: RoleId) -> Result<u8, NodeIdError> {
    let out = NodeIdError::OutOfRange { role };
    match role {
        RoleId::Ccu => Ok(1),
        RoleId::Vehicle => Ok(2),
        RoleId::Driver => Ok(3),
        RoleId::Ebcu(u) if (1..=UNITS).contains(&u) => Ok(EBCU_BASE + u as u8),
        RoleId::Tcu(c) if (1..=CARS).contains(&c) => Ok(TCU_BASE + c as u8),
        RoleId::Ebcu(_) | RoleId::Tcu(_) => Err(out),
    }
}

/// The role of node-ID `id`, if the map gives it one.
pub fn role_of_node(id: u8) -> Option<RoleId> {
    let n = usize::from(id);
    match id {
        1 => Some(RoleId::Ccu),
        2 => Some(RoleId::Vehicle),
        3 => Some(RoleId::Driver),
        _ if (16..=31).contains(&id) => Some(RoleId::Ebcu(n - usize::from(EBCU_BASE))),
        _ if (32..=63).contains(&id) => Some(RoleId::Tcu(n - usize::from(TCU_BASE))),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_role_has_one_id_in_cia_301s_range_and_the_map_goes_back() {
        let mut roles = vec![RoleId::Ccu, RoleId::Vehicle, RoleId::Driver];
        roles.extend((1..=UNITS).map(RoleId::Ebcu));
        roles.extend((1..=CARS).map(RoleId::Tcu));
        let mut seen = std::collections::BTreeSet::new();
        for r in roles {
            let id = node_id(r).unwrap();
            assert!((1..=127).contains(&id), "{r}: {id}");
            assert!(seen.insert(id), "{r}: {id} twice");
            assert_eq!(role_of_node(id), Some(r));
        }
        assert_eq!(seen.len(), 3 + UNITS + CARS);
        assert_eq!(node_id(RoleId::Ebcu(2)), Ok(17));
        assert_eq!(node_id(RoleId::Tcu(3)), Ok(34));
        for free in [0, 4, 15, 64, 127] {
            assert_eq!(role_of_node(free), None, "{free}");
        }
    }

    #[test]
    fn a_role_beyond_the_map_is_refused_by_name() {
        let e = node_id(RoleId::Tcu(33)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "TCU33: no CANopen node-ID; expected an EBCU of unit 1-16 or a TCU of car 1-32"
        );
        assert!(node_id(RoleId::Ebcu(0)).is_err());
    }
}
