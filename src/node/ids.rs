//! The IDs of every role's messages, looked up in the tables `build.rs` generates from the DBC:
//! no ID is computed or written here.

use super::role::{NodeError, RoleId};
use crate::wire::MessageDef;
use crate::wire::sig;

/// The instance `n` (from 1) of a generated ID list.
fn nth(ids: &[u32], n: usize) -> Option<u32> {
    ids.get(n.checked_sub(1)?).copied()
}

pub fn unit_command(unit: usize) -> Option<u32> {
    nth(sig::unit_brake_command::IDS, unit)
}

pub fn feedback(car: usize) -> Option<u32> {
    nth(sig::electric_brake_feedback::IDS, car)
}

pub fn rail_adhesion(unit: usize) -> Option<u32> {
    nth(sig::rail_adhesion::IDS, unit)
}

pub fn car_status(car: usize) -> Option<u32> {
    nth(sig::car_brake_status::IDS, car)
}

/// The NodeStatus (heartbeat) of a role; the driver's desk has none.
pub fn node_status(role: RoleId) -> Option<u32> {
    use sig::node_status as ns;
    match role {
        RoleId::Driver => None,
        RoleId::Ccu => Some(ns::CCU_ID),
        RoleId::Vehicle => Some(ns::VEHICLE_ID),
        RoleId::Ebcu(u) => nth(ns::EBCU_IDS, u),
        RoleId::Tcu(c) => nth(ns::TCU_IDS, c),
    }
}

/// The DBC's message of `id`, or an error naming `what` was looked for.
pub fn message(id: Option<u32>, what: &str) -> Result<&'static MessageDef, NodeError> {
    id.and_then(MessageDef::by_id)
        .ok_or_else(|| NodeError::NoMessage { what: what.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_follow_the_dbc_names() {
        let name = |id: Option<u32>| id.and_then(MessageDef::by_id).map(|m| m.name);
        assert_eq!(name(unit_command(2)), Some("UnitBrakeCommand_02"));
        assert_eq!(name(feedback(32)), Some("ElectricBrakeFeedback_32"));
        assert_eq!(name(car_status(1)), Some("CarBrakeStatus_01"));
        assert_eq!(
            name(node_status(RoleId::Ebcu(3))),
            Some("NodeStatus_EBCU03")
        );
        assert_eq!(name(node_status(RoleId::Tcu(7))), Some("NodeStatus_TCU07"));
        assert_eq!(
            name(node_status(RoleId::Vehicle)),
            Some("NodeStatus_Vehicle")
        );
        assert_eq!(unit_command(0), None);
        assert_eq!(unit_command(17), None);
        assert_eq!(node_status(RoleId::Driver), None);
    }
}
