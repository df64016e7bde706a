//! A node's dictionary as its SDO server sees it, and its heartbeat's cadence.

use crate::node::canopen::cob;
use crate::node::canopen::live::Live;
use crate::node::canopen::nmt::State;
use crate::node::canopen::od::Common;
use crate::node::canopen::pdo::Pdos;
use crate::node::canopen::sdo::{Abort, Dictionary, Value};
use crate::node::heartbeat::Cadence;

/// The common objects, the PDO objects and the live values, as one dictionary.
pub(super) struct NodeDict<'a> {
    pub common: &'a mut Common,
    pub live: &'a Live,
    pub pdo: &'a Pdos,
}

impl Dictionary for NodeDict<'_> {
    fn read(&self, index: u16, sub: u8) -> Result<Value, Abort> {
        self.live
            .read(index, sub)
            .or_else(|| self.pdo.read(index, sub))
            .unwrap_or_else(|| self.common.read(index, sub))
    }

    fn write(&mut self, index: u16, sub: u8, data: &[u8], state: State) -> Result<(), Abort> {
        match self
            .live
            .write(index, sub)
            .or_else(|| self.pdo.write(index, sub))
        {
            Some(a) => Err(a),
            None => self.common.write(index, sub, data, state),
        }
    }
}

/// The producer heartbeat time a node starts with: the DBC's cycle of the heartbeats.
pub fn heartbeat_ms() -> u16 {
    crate::wire::MessageDef::by_id(cob::heartbeat(1))
        .and_then(|m| u16::try_from(m.cycle_ms).ok())
        .unwrap_or(100)
}

/// The heartbeat every `ms` at a tick of `tick_us`, in the phase its DBC start delay gives (the
/// heartbeats of a tick's nodes spread over their cycle).
pub(super) fn heartbeat_cadence(ms: u16, tick_us: u64, node: u8) -> Option<Cadence> {
    let n = (u64::from(ms) * 1000).div_ceil(tick_us.max(1));
    let phase = crate::wire::MessageDef::by_id(cob::heartbeat(u32::from(node)))
        .map_or(0, |m| Cadence::of(m, tick_us).1);
    (n > 0).then_some(Cadence(n, phase % n))
}
