//! CANopen on the brake bus (IEC 61375-3-3, CiA 301), issue 30: every role a CANopen node.
//! Pure: frames and ticks in, frames out (docs/canopen.md).
//!
//! - [`node_id`]: which CANopen node each role is; [`cob`]: the services' COB-IDs, from the DBC;
//! - [`nmt`]: the NMT slave state machine; [`slave`]: a role's node (NMT, heartbeat, SDO, EMCY,
//!   the CCU's NMT master), which `RoleCore` holds;
//! - [`sdo`]: the SDO server, expedited and segmented, against a node's dictionary: [`od`], the
//!   common objects, [`live`], each PDO's signals as last sent or taken, and [`pdo`], the PDOs'
//!   communication and mapping objects; [`eds`]: a node's EDS;
//! - [`emcy`]: the emergency object of each fault the roles detect, the error register and
//!   the error history;
//! - [`watch`]: what the CCU hears of each node's heartbeat and EMCY, for the report;
//! - [`sync`]: the tick index from SYNC counters (`--tick-source sync`);
//! - [`heartbeat`]: a heartbeat consumer (0x1016), in the alive ticks the receivers count (no
//!   role uses it yet).

pub mod cob;
pub mod eds;
pub mod emcy;
pub mod heartbeat;
pub mod live;
pub mod nmt;
pub mod node_id;
pub mod od;
pub mod own;
pub mod pdo;
pub mod sdo;
pub mod sdo_client;
pub mod slave;
pub mod sync;
pub mod watch;

pub use nmt::{Command, Nmt, NmtChange, State};
pub use node_id::{NodeIdError, node_id, role_of_node};
