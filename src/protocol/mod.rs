//! The wire: the message tables generated from `dbc/emu_brake.dbc`, the signal codec over them,
//! AUTOSAR E2E Profile 1 protection, and candump logs.

pub mod busload;
pub mod candump;
pub mod check;
pub mod codec;
pub mod e2e;

/// A signal as the DBC defines it (little endian, `phys = raw·factor + offset`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalDef {
    pub name: &'static str,
    pub start: u32,
    pub len: u32,
    pub signed: bool,
    pub factor: f64,
    pub offset: f64,
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
    /// `VAL_` table: raw value → name.
    pub choices: &'static [(i64, &'static str)],
    pub comment: &'static str,
}

/// A message as the DBC defines it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MessageDef {
    pub id: u32,
    pub name: &'static str,
    pub dlc: u8,
    pub transmitter: &'static str,
    /// `GenMsgCycleTime` at the default 10 ms tick.
    pub cycle_ms: u32,
    /// Sent every N ticks (`EmuTickMultiple`); 0 = a fixed `cycle_ms`.
    pub tick_multiple: u32,
    /// `EmuE2EDataId`: protected with AUTOSAR E2E Profile 1 under this Data ID.
    pub e2e_data_id: Option<u16>,
    pub comment: &'static str,
    pub signals: &'static [SignalDef],
}

mod generated {
    use super::{MessageDef, SignalDef};
    include!(concat!(env!("OUT_DIR"), "/wire.rs"));
}
pub use generated::{DBC_TEXT, MESSAGES};

impl MessageDef {
    pub fn by_id(id: u32) -> Option<&'static MessageDef> {
        MESSAGES.iter().find(|m| m.id == id)
    }
    pub fn by_name(name: &str) -> Option<&'static MessageDef> {
        MESSAGES.iter().find(|m| m.name == name)
    }
    pub fn signal(&self, name: &str) -> Option<&'static SignalDef> {
        self.signals.iter().find(|s| s.name == name)
    }
    /// The family a per-instance message belongs to: `CarBrakeStatus_05` → `CarBrakeStatus`.
    pub fn family(&self) -> &'static str {
        self.name.split('_').next().unwrap_or(self.name)
    }
    /// The cycle time at a given tick.
    pub fn cycle_at(&self, tick_ms: f64) -> f64 {
        if self.tick_multiple > 0 {
            tick_ms * f64::from(self.tick_multiple)
        } else {
            f64::from(self.cycle_ms)
        }
    }
}
