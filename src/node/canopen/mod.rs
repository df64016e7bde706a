//! CANopen on the brake bus (IEC 61375-3-3, CiA 301), issue 30: the pieces that are pure state
//! and numbers, ahead of the bus's move to CANopen's identifiers (the DBC's NodeStatus frames
//! still hold the heartbeat range, 0x700 + node, so none of this is on the bus yet).
//!
//! - [`node_id`]: which CANopen node each role is;
//! - [`nmt`]: the NMT slave state machine every node runs;
//! - [`sdo`]: the SDO server, expedited and segmented, against a node's object dictionary;
//! - [`emcy`]: the emergency object of each fault the roles detect, the error register and
//!   the error history.
//! - [`heartbeat`]: the heartbeat consumer (0x1016), in the alive ticks the receivers count.
//! - [`od`]: the communication profile's objects every node has, one table, and [`eds`]: a
//!   node's EDS written from it.

pub mod cob;
pub mod eds;
pub mod emcy;
pub mod heartbeat;
pub mod live;
pub mod nmt;
pub mod node_id;
pub mod od;
pub mod sdo;
pub mod slave;
pub mod sync;
pub mod watch;

pub use nmt::{Command, Nmt, NmtChange, State};
pub use node_id::{NodeIdError, node_id, role_of_node};
