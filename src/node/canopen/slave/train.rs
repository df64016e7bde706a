//! A node's part in inauguration (issue 31): the role's own objects, the train directory the
//! vehicle was written, and the CCU's own service frames while it forms the train.

use super::Slave;
use crate::node::canopen::{cob, own};

impl Slave {
    /// The role's own objects (an EBCU's unit, the vehicle's train directory).
    pub fn describe(&mut self, own: own::Own) {
        self.od.own = own;
    }

    /// The master forms the train: it starts no node by itself (`send` does, once formed),
    /// and its SDO client hears the responses of `servers`.
    pub fn form_train(&mut self, servers: impl Iterator<Item = u8>) {
        self.forming = servers.map(cob::sdo_tx).collect();
    }

    /// A service frame of the role's own (the CCU's NMT commands and SDO requests); it
    /// allocates only when a formation sends more than the outbox holds.
    pub fn send(&mut self, id: u32, data: &[u8]) {
        self.push(id, data);
    }

    /// The train directory, when one was written since the last call.
    pub fn take_train(&mut self) -> Option<own::TrainObjects> {
        match &mut self.od.own {
            own::Own::Train(t) if t.written => {
                t.written = false;
                Some(t.clone())
            }
            _ => None,
        }
    }
}
