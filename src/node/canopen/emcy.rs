//! EMCY (CiA 301 §7.2.7): the emergency object a node sends when a fault it detects begins or
//! ends, with its error register (0x1001) and its pre-defined error field (0x1003, the
//! history, newest first). Pure: the roles' typed events in, the 8 data bytes out.
//!
//! | a role's event | EMCY error code | error register bit |
//! | --- | --- | --- |
//! | bus-off reported by the controller | 0x8140 (recovered from bus-off) | communication |
//! | DriverCommand, BrakeCommand, a request, a feedback or a unit's command lost | 0x8250 (RPDO timeout) | communication |
//! | a node's heartbeat missing (the CCU) | 0x8130 (heartbeat error) | communication |
//! | the converter failed (a TCU) | 0x5000 (device hardware) | generic |
//! | EB latched for a failure (the CCU) | 0xFF01 (this node's: EB latched) | device profile |
//!
//! A fault that clears (a node back, a unit's command back) sends 0x0000 with the register as it
//! now is. The driver's own EB, the releases and the motion's milestones are not faults.

use crate::node::{Cause, Latch};

/// The error register's bits (CiA 301 Table 47) this node sets.
pub mod register {
    pub const GENERIC: u8 = 0x01;
    pub const COMMUNICATION: u8 = 0x10;
    pub const DEVICE_PROFILE: u8 = 0x20;
}

/// The error field's depth: the newest errors kept (0x1003 sub-indices 1-8).
pub const HISTORY: usize = 8;

/// One emergency.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Emcy {
    pub code: u16,
    /// The register's bit this error sets (none for "error reset").
    pub bit: u8,
}

impl Emcy {
    pub const RESET: Emcy = Emcy { code: 0, bit: 0 };

    /// The EMCY of a role's event, if it is a fault or the end of one.
    pub fn of(cause: &Cause) -> Option<Emcy> {
        use register::*;
        let (code, bit) = match cause {
            Cause::BusOff => (0x8140, COMMUNICATION),
            Cause::DriverLost
            | Cause::CommandLost
            | Cause::FeedbackLost { .. }
            | Cause::RequestLost
            | Cause::UnitCommandLost { lost: true, .. } => (0x8250, COMMUNICATION),
            Cause::NodeMissing { missing: true, .. } => (0x8130, COMMUNICATION),
            Cause::ConverterFault => (0x5000, GENERIC),
            Cause::EbLatched { why } if *why != Latch::Handle => (0xFF01, DEVICE_PROFILE),
            Cause::NodeMissing { missing: false, .. }
            | Cause::UnitCommandLost { lost: false, .. } => return Some(Emcy::RESET),
            _ => return None,
        };
        Some(Emcy { code, bit })
    }
}

/// A node's error register and history.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Errors {
    register: u8,
    history: [u32; HISTORY],
    len: usize,
}

impl Errors {
    /// The error register (0x1001).
    pub fn register(&self) -> u8 {
        self.register
    }

    /// The history (0x1003 sub-indices 1 to `len`), newest first: the error code in the low 16
    /// bits, nothing of this node's in the high.
    pub fn history(&self) -> &[u32] {
        self.history.get(..self.len).unwrap_or(&[])
    }

    /// Writing 0 to 0x1003 sub-index 0 clears the history (CiA 301); the register stays.
    pub fn clear_history(&mut self) {
        self.len = 0;
    }

    /// Records `e`; the EMCY's 8 data bytes to send: the code, the register, and five bytes of
    /// this node's, zero. An error reset clears the register (this node's faults do not
    /// overlap: a reset is the end of the one that was).
    pub fn record(&mut self, e: Emcy) -> [u8; 8] {
        if e == Emcy::RESET {
            self.register = 0;
        } else {
            self.register |= e.bit | register::GENERIC;
            self.history.copy_within(..HISTORY - 1, 1);
            if let Some(newest) = self.history.first_mut() {
                *newest = u32::from(e.code);
            }
            self.len = (self.len + 1).min(HISTORY);
        }
        let c = e.code.to_le_bytes();
        [c[0], c[1], self.register, 0, 0, 0, 0, 0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::RoleId;

    #[test]
    fn each_fault_of_the_roles_has_its_code_and_the_rest_none() {
        let of = |c: Cause| Emcy::of(&c).map(|e| e.code);
        assert_eq!(of(Cause::BusOff), Some(0x8140));
        assert_eq!(of(Cause::CommandLost), Some(0x8250));
        assert_eq!(of(Cause::FeedbackLost { car: 2 }), Some(0x8250));
        let node = RoleId::Tcu(2);
        assert_eq!(
            of(Cause::NodeMissing {
                node,
                missing: true
            }),
            Some(0x8130)
        );
        assert_eq!(
            of(Cause::NodeMissing {
                node,
                missing: false
            }),
            Some(0)
        );
        assert_eq!(of(Cause::ConverterFault), Some(0x5000));
        assert_eq!(
            of(Cause::EbLatched {
                why: Latch::DriverLost
            }),
            Some(0xFF01)
        );
        assert_eq!(
            of(Cause::EbLatched { why: Latch::Handle }),
            None,
            "the driver's own EB"
        );
        assert_eq!(of(Cause::EbReleased), None);
        assert_eq!(of(Cause::Standstill { x_m: 1.0 }), None);
    }

    #[test]
    fn the_register_and_history_follow_the_emergencies() {
        let mut e = Errors::default();
        let f = e.record(Emcy::of(&Cause::ConverterFault).unwrap());
        assert_eq!(f, [0x00, 0x50, 0x01, 0, 0, 0, 0, 0]);
        let f = e.record(Emcy::of(&Cause::RequestLost).unwrap());
        assert_eq!(f, [0x50, 0x82, 0x11, 0, 0, 0, 0, 0]);
        assert_eq!(e.history(), [0x8250, 0x5000], "newest first");
        assert_eq!(e.record(Emcy::RESET), [0, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(e.register(), 0);
        assert_eq!(e.history().len(), 2, "a reset is not an error");
        for _ in 0..10 {
            e.record(Emcy::of(&Cause::BusOff).unwrap());
        }
        assert_eq!(e.history().len(), HISTORY);
        e.clear_history();
        assert!(e.history().is_empty());
    }
}
