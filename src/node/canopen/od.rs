//! The objects every node's dictionary has (CiA 301's communication profile), one table that
//! the SDO server answers from ([`Common`], a [`Dictionary`]) and that an EDS is written from
//! (`eds`), so the two cannot differ.

use super::emcy::{Errors, HISTORY};
use super::nmt::State;
use super::sdo::{Abort, Dictionary, Value};
use crate::node::RoleId;

/// CiA 301's data types (Table 44) that these objects use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    Boolean,
    Integer8,
    Integer16,
    Integer32,
    Integer64,
    Unsigned8,
    Unsigned16,
    Unsigned32,
    Unsigned40,
    Unsigned48,
    Unsigned64,
    VisibleString,
}

impl DataType {
    /// Its index in the dictionary's data-type area, as an EDS writes it (and a dummy mapping
    /// entry names it).
    pub fn code(self) -> u16 {
        match self {
            DataType::Boolean => 0x0001,
            DataType::Integer8 => 0x0002,
            DataType::Integer16 => 0x0003,
            DataType::Integer32 => 0x0004,
            DataType::Unsigned8 => 0x0005,
            DataType::Unsigned16 => 0x0006,
            DataType::Unsigned32 => 0x0007,
            DataType::VisibleString => 0x0009,
            DataType::Integer64 => 0x0015,
            DataType::Unsigned40 => 0x0018,
            DataType::Unsigned48 => 0x0019,
            DataType::Unsigned64 => 0x001B,
        }
    }

    /// The bytes a value of it has (a string: none fixed).
    pub fn bytes(self) -> usize {
        match self {
            DataType::Boolean | DataType::Integer8 | DataType::Unsigned8 => 1,
            DataType::Integer16 | DataType::Unsigned16 => 2,
            DataType::Integer32 | DataType::Unsigned32 => 4,
            DataType::Unsigned40 => 5,
            DataType::Unsigned48 => 6,
            DataType::Integer64 | DataType::Unsigned64 => 8,
            DataType::VisibleString => 0,
        }
    }

    /// The smallest type that holds a DBC signal of `len` bits, signed or not.
    pub fn holding(len: u32, signed: bool) -> Self {
        match (len, signed) {
            (0..=8, true) => DataType::Integer8,
            (9..=16, true) => DataType::Integer16,
            (17..=32, true) => DataType::Integer32,
            (_, true) => DataType::Integer64,
            (0..=8, false) => DataType::Unsigned8,
            (9..=16, false) => DataType::Unsigned16,
            (17..=32, false) => DataType::Unsigned32,
            (33..=40, false) => DataType::Unsigned40,
            (41..=48, false) => DataType::Unsigned48,
            _ => DataType::Unsigned64,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    ReadOnly,
    ReadWrite,
    Const,
}

impl Access {
    pub fn eds(self) -> &'static str {
        match self {
            Access::ReadOnly => "ro",
            Access::ReadWrite => "rw",
            Access::Const => "const",
        }
    }
}

/// One entry: an index and sub-index, its name, type and access.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    pub index: u16,
    pub sub: u8,
    pub name: &'static str,
    pub ty: DataType,
    pub access: Access,
}

pub(super) const fn e(
    index: u16,
    sub: u8,
    name: &'static str,
    ty: DataType,
    access: Access,
) -> Entry {
    Entry {
        index,
        sub,
        name,
        ty,
        access,
    }
}

use Access::*;
use DataType::*;

/// The communication profile's objects a node has. 0x1003's sub-indices 1-8 are the history.
pub const ENTRIES: [Entry; 20] = [
    e(0x1000, 0, "Device type", Unsigned32, ReadOnly),
    e(0x1001, 0, "Error register", Unsigned8, ReadOnly),
    e(0x1003, 0, "Number of errors", Unsigned8, ReadWrite),
    e(0x1003, 1, "Standard error field 1", Unsigned32, ReadOnly),
    e(0x1003, 2, "Standard error field 2", Unsigned32, ReadOnly),
    e(0x1003, 3, "Standard error field 3", Unsigned32, ReadOnly),
    e(0x1003, 4, "Standard error field 4", Unsigned32, ReadOnly),
    e(0x1003, 5, "Standard error field 5", Unsigned32, ReadOnly),
    e(0x1003, 6, "Standard error field 6", Unsigned32, ReadOnly),
    e(0x1003, 7, "Standard error field 7", Unsigned32, ReadOnly),
    e(0x1003, 8, "Standard error field 8", Unsigned32, ReadOnly),
    e(0x1008, 0, "Manufacturer device name", VisibleString, Const),
    e(0x1017, 0, "Producer heartbeat time", Unsigned16, ReadWrite),
    e(0x1018, 1, "Vendor-ID", Unsigned32, ReadOnly),
    e(0x1018, 2, "Product code", Unsigned32, ReadOnly),
    e(0x1018, 3, "Revision number", Unsigned32, ReadOnly),
    e(0x1018, 4, "Serial number", Unsigned32, ReadOnly),
    e(0x3000, 1, "Tick (us)", Unsigned32, ReadOnly),
    e(0x3000, 2, "Receive timeout (ticks)", Unsigned32, ReadWrite),
    e(
        0x3000,
        3,
        "Frames lost in a row that the next may follow",
        Unsigned8,
        ReadOnly,
    ),
];

/// The node's own parameters (0x3000): its tick, and its receivers' timeout, which a write in
/// pre-operational may shorten but never lengthen past the run's (`--timeout-ticks`): the
/// receivers' windows were sized for it, and an unauthenticated write can make the node
/// stricter, never laxer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeParams {
    pub tick_us: u32,
    pub timeout_ticks: u32,
    /// The longest timeout that may be written: the run's.
    pub max_timeout: u32,
    pub max_lost: u8,
}

impl Default for NodeParams {
    fn default() -> Self {
        let t = crate::node::config::DEFAULT_TIMEOUT_TICKS;
        Self {
            tick_us: 10_000,
            timeout_ticks: t,
            max_timeout: t,
            max_lost: crate::node::config::DEFAULT_MAX_LOST,
        }
    }
}

/// The product code a role has in its identity (0x1018 sub 2).
pub fn product_code(role: RoleId) -> u32 {
    match role {
        RoleId::Ccu => 1,
        RoleId::Vehicle => 2,
        RoleId::Driver => 3,
        RoleId::Ebcu(_) => 4,
        RoleId::Tcu(_) => 5,
    }
}

/// The build's revision number: its major version in the high 16 bits, its minor in the low.
pub fn revision() -> u32 {
    let v = |s: &str| s.parse::<u32>().unwrap_or(0);
    (v(env!("CARGO_PKG_VERSION_MAJOR")) << 16) | v(env!("CARGO_PKG_VERSION_MINOR"))
}

/// The common objects of one node: its identity, name, errors and heartbeat time.
#[derive(Debug, Clone, PartialEq)]
pub struct Common {
    pub role: RoleId,
    pub node: u8,
    pub name: Value,
    pub errors: Errors,
    pub heartbeat_ms: u16,
    /// The revision number: the crate's major version in the high 16 bits, minor in the low.
    pub revision: u32,
    pub params: NodeParams,
    /// The receive timeout was written: the role's receivers follow it.
    pub retimed: bool,
    /// The role's own objects (an EBCU's unit, the vehicle's train).
    pub own: super::own::Own,
}

impl Common {
    /// `role`'s common objects as it starts: no error, a heartbeat each `heartbeat_ms`,
    /// `revision` its build's (major << 16 | minor).
    pub fn of(
        role: RoleId,
        heartbeat_ms: u16,
        revision: u32,
    ) -> Result<Self, super::node_id::NodeIdError> {
        let node = super::node_id::node_id(role)?;
        let name = format!("emu-brake {role}");
        Ok(Self {
            role,
            node,
            name: Value::of(name.as_bytes()).unwrap_or_default(),
            errors: Errors::default(),
            heartbeat_ms,
            revision,
            params: NodeParams::default(),
            retimed: false,
            own: super::own::Own::None,
        })
    }

    /// Every entry it has: the common table's and its own.
    pub fn entries(&self) -> Vec<Entry> {
        let mut v = ENTRIES.to_vec();
        v.extend(self.own.entries());
        v
    }

    /// With the node's own parameters.
    pub fn with_params(self, params: NodeParams) -> Self {
        Self { params, ..self }
    }

    fn bytes(b: &[u8]) -> Result<Value, Abort> {
        Value::of(b).ok_or(Abort::LengthMismatch)
    }

    fn u32s(v: u32) -> Result<Value, Abort> {
        Self::bytes(&v.to_le_bytes())
    }
}

impl Dictionary for Common {
    fn read(&self, index: u16, sub: u8) -> Result<Value, Abort> {
        if let Some(r) = self.own.read(index, sub) {
            return r;
        }
        let history = self.errors.history();
        match (index, sub) {
            (0x1000, 0) => Self::u32s(0),
            (0x1001, 0) => Self::bytes(&[self.errors.register()]),
            (0x1003, 0) => Self::bytes(&[history.len() as u8]),
            (0x1003, s) if usize::from(s) <= HISTORY => match history.get(usize::from(s) - 1) {
                Some(code) => Self::u32s(*code),
                None => Err(Abort::NoSubIndex),
            },
            (0x1008, 0) => Ok(self.name),
            (0x1017, 0) => Self::bytes(&self.heartbeat_ms.to_le_bytes()),
            (0x1018, 0) => Self::bytes(&[4]),
            (0x1018, 1) => Self::u32s(0),
            (0x1018, 2) => Self::u32s(product_code(self.role)),
            (0x1018, 3) => Self::u32s(self.revision),
            (0x1018, 4) => Self::u32s(u32::from(self.node)),
            (0x3000, 0) => Self::bytes(&[3]),
            (0x3000, 1) => Self::u32s(self.params.tick_us),
            (0x3000, 2) => Self::u32s(self.params.timeout_ticks),
            (0x3000, 3) => Self::bytes(&[self.params.max_lost]),
            (0x1000 | 0x1001 | 0x1003 | 0x1008 | 0x1017 | 0x1018 | 0x3000, _) => {
                Err(Abort::NoSubIndex)
            }
            _ => Err(Abort::NoObject),
        }
    }

    fn write(&mut self, index: u16, sub: u8, data: &[u8], state: State) -> Result<(), Abort> {
        if let Some(r) = self.own.write(index, sub, data, state) {
            return r;
        }
        match (index, sub) {
            // Only 0 may be written: it clears the history (CiA 301 §7.5.2.5).
            (0x1003, 0) => match data {
                [0] => {
                    self.errors.clear_history();
                    Ok(())
                }
                [_] => Err(Abort::ValueRange),
                _ => Err(Abort::LengthMismatch),
            },
            (0x1017, 0) => {
                if state != State::PreOperational {
                    return Err(Abort::DeviceState);
                }
                let b = <[u8; 2]>::try_from(data).map_err(|_| Abort::LengthMismatch)?;
                self.heartbeat_ms = u16::from_le_bytes(b);
                Ok(())
            }
            (0x3000, 2) => {
                if state != State::PreOperational {
                    return Err(Abort::DeviceState);
                }
                let b = <[u8; 4]>::try_from(data).map_err(|_| Abort::LengthMismatch)?;
                match u32::from_le_bytes(b) {
                    0 => Err(Abort::ValueTooLow),
                    t if t > self.params.max_timeout => Err(Abort::ValueTooHigh),
                    t => {
                        self.params.timeout_ticks = t;
                        self.retimed = true;
                        Ok(())
                    }
                }
            }
            _ => match ENTRIES.iter().find(|e| e.index == index && e.sub == sub) {
                Some(_) => Err(Abort::WriteOfReadOnly),
                None if ENTRIES.iter().any(|e| e.index == index) => Err(Abort::NoSubIndex),
                None => Err(Abort::NoObject),
            },
        }
    }
}

#[cfg(test)]
#[path = "od/tests.rs"]
mod tests;
