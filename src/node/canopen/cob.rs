//! The COB-IDs of CiA 301's services (the predefined connection set), from the DBC: each
//! service's first message is node 1's (the CCU), so node n's is that plus n − 1.

use super::role_of_node;
use crate::node::RoleId;
use crate::wire::{MessageDef, sig};

/// NMT commands, from the master.
pub const NMT: u32 = sig::nmt::FIRST_ID;
/// SYNC, from its producer.
pub const SYNC: u32 = sig::sync::FIRST_ID;
/// The highest node-ID CiA 301 allows.
pub const MAX_NODE: u32 = 127;

fn of_node(first: u32, node: u32) -> u32 {
    first - 1 + node
}

/// The heartbeat COB-ID of node `node` (0x700 + node-ID).
pub fn heartbeat(node: u32) -> u32 {
    of_node(sig::heartbeat::CCU_ID, node)
}

/// The node a heartbeat COB-ID is of.
pub fn heartbeat_node(id: u32) -> Option<u8> {
    let n = id.checked_sub(heartbeat(0))?;
    (1..=MAX_NODE).contains(&n).then_some(n as u8)
}

/// The heartbeats the DBC has: the nodes of the train's roles.
pub fn heartbeats() -> impl Iterator<Item = u32> {
    crate::wire::MESSAGES
        .iter()
        .filter(|m| m.family() == "Heartbeat")
        .map(|m| m.id)
}

/// Node `node`'s SDO responses (server to client, 0x580 + node-ID).
pub fn sdo_tx(node: u8) -> u32 {
    of_node(sig::sdo_tx::CCU_ID, u32::from(node))
}

/// Node `node`'s SDO requests (client to server, 0x600 + node-ID).
pub fn sdo_rx(node: u8) -> u32 {
    of_node(sig::sdo_rx::CCU_ID, u32::from(node))
}

/// Node `node`'s emergency object (0x80 + node-ID).
pub fn emcy(node: u8) -> u32 {
    of_node(sig::emcy::CCU_ID, u32::from(node))
}

/// The sender of a service's COB-ID, if `id` is a service's: the CCU sends NMT and SYNC (a
/// rig's master may too); a node its heartbeat, EMCY and SDO responses; a rig's client the
/// SDO requests (no role).
pub fn sender(id: u32) -> Option<Option<RoleId>> {
    let m = MessageDef::by_id(id)?;
    let node = |first: u32| u8::try_from(id + 1 - first).ok().and_then(role_of_node);
    Some(match m.family() {
        "NMT" | "SYNC" => Some(RoleId::Ccu),
        "Heartbeat" => node(sig::heartbeat::CCU_ID),
        "EMCY" => node(sig::emcy::CCU_ID),
        "SdoTx" => node(sig::sdo_tx::CCU_ID),
        "SdoRx" => None,
        _ => return None,
    })
}

/// Whether `id` is one of CiA 301's services (not a PDO).
/// Whether `id` is a node's SDO response.
pub fn is_sdo_tx(id: u32) -> bool {
    MessageDef::by_id(id).is_some_and(|m| m.family() == "SdoTx")
}

/// The node an SDO response `id` is of.
pub fn sdo_tx_node(id: u32) -> Option<u8> {
    let base = sdo_tx(1).checked_sub(1)?;
    u8::try_from(id.checked_sub(base)?)
        .ok()
        .filter(|_| is_sdo_tx(id))
}

pub fn is_service(id: u32) -> bool {
    MessageDef::by_id(id).is_some_and(|m| {
        matches!(
            m.family(),
            "NMT" | "SYNC" | "EMCY" | "SdoTx" | "SdoRx" | "Heartbeat"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::MessageDef;

    #[test]
    fn every_heartbeat_of_the_dbc_is_its_nodes() {
        for m in crate::wire::MESSAGES
            .iter()
            .filter(|m| m.family() == "Heartbeat")
        {
            let n = heartbeat_node(m.id).unwrap();
            assert_eq!(heartbeat(u32::from(n)), m.id, "{}", m.name);
            assert_eq!((m.dlc, m.fd, m.secoc), (1, false, None), "{}", m.name);
        }
        let ccu = crate::node::canopen::node_id(crate::node::RoleId::Ccu).unwrap();
        let m = MessageDef::by_id(heartbeat(u32::from(ccu))).unwrap();
        assert_eq!(m.name, "Heartbeat_CCU");
        assert_eq!(heartbeat_node(heartbeat(0)), None);
        assert_eq!(heartbeat_node(heartbeat(128)), None);
        for n in [1u8, 3, 16, 63] {
            let name = |id| MessageDef::by_id(id).unwrap().name;
            let role = crate::node::canopen::role_of_node(n).unwrap().key_name();
            let role = if role == "DriverDesk" {
                "Desk".to_string()
            } else {
                role
            };
            assert_eq!(name(sdo_tx(n)), format!("SdoTx_{role}"));
            assert_eq!(name(sdo_rx(n)), format!("SdoRx_{role}"));
            assert_eq!(name(emcy(n)), format!("EMCY_{role}"));
            assert!(is_service(sdo_tx(n)) && is_service(emcy(n)));
        }
        assert!(is_service(NMT) && is_service(SYNC) && !is_service(sig::brake_command::FIRST_ID));
    }
}
