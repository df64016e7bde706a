//! The roles' state changes as typed events: the tick, the role, and the cause. The text report
//! formats them; tests match on the variants.

use super::role::{RoleId, Tick};
use crate::model::curves::BrakeLevel;
use serde::Serialize;
use std::fmt;

/// Why the CCU latched EB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Latch {
    /// The driver put the handle to EB.
    Handle,
    /// The emergency loop opened (it is energised to release).
    LoopOpen,
    /// The DriverCommand timed out.
    DriverLost,
}

/// A state change of a role.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "cause", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Cause {
    /// The controller went bus-off (an error frame): BUS_ERROR in every later heartbeat.
    BusOff,
    /// CCU: EB latched, and why.
    EbLatched { why: Latch },
    /// CCU: EB released at standstill with the handle at REL.
    EbReleased,
    /// CCU: the DriverCommand timed out.
    DriverLost,
    /// CCU: a node's heartbeat went missing, or came back.
    NodeMissing { node: RoleId, missing: bool },
    /// CCU: a node reports FAULT, or recovered.
    NodeFault { node: RoleId, faulty: bool },
    /// EBCU: the BrakeCommand timed out; EB latched here, pneumatic only.
    CommandLost,
    /// EBCU: the local EB released at standstill with the command back at REL.
    LocalEbReleased,
    /// EBCU: a motor car's ElectricBrakeFeedback timed out.
    FeedbackLost { car: usize },
    /// TCU: the converter failed (a fault injection).
    ConverterFault,
    /// TCU: the UnitBrakeCommand timed out; electric brake off.
    RequestLost,
    /// Vehicle: the first BrakeCommand with a level; motion starts.
    BrakeApplied { level: BrakeLevel },
    /// Vehicle: a unit's UnitBrakeCommand timed out (emergency pressure on its cars), or came back.
    UnitCommandLost { first_car: usize, lost: bool },
    /// Vehicle: standstill.
    Standstill { x_m: f64 },
    /// CCU: the units on the bus formed this train (`TM+MMT`), front first, and their EBCUs'
    /// node-IDs in that order.
    TrainFormed { consist: String, nodes: Vec<u8> },
    /// CCU: the units on the bus do not make a train, and why: it is not started.
    FormationRefused { why: super::inauguration::Refusal },
    /// CCU: a unit (or a TCU) joined or left while the train moved: a fault, never a
    /// re-formation.
    UnitChangedInMotion { node: u8 },
    /// Vehicle: it took the train the CCU wrote into it, and stands at v0 for its next stop.
    TrainTaken { consist: String },
}

impl Cause {
    /// The names of the causes that are safety reactions, as the report's `cause` spells them.
    pub const SAFETY_NAMES: [&'static str; 11] = [
        "bus_off",
        "unit_changed_in_motion",
        "eb_latched",
        "driver_lost",
        "node_missing",
        "node_fault",
        "command_lost",
        "feedback_lost",
        "converter_fault",
        "request_lost",
        "unit_command_lost",
    ];

    /// The report's `cause`.
    pub fn name(&self) -> &'static str {
        match self {
            Cause::BusOff => "bus_off",
            Cause::EbLatched { .. } => "eb_latched",
            Cause::EbReleased => "eb_released",
            Cause::DriverLost => "driver_lost",
            Cause::NodeMissing { .. } => "node_missing",
            Cause::NodeFault { .. } => "node_fault",
            Cause::CommandLost => "command_lost",
            Cause::LocalEbReleased => "local_eb_released",
            Cause::FeedbackLost { .. } => "feedback_lost",
            Cause::ConverterFault => "converter_fault",
            Cause::RequestLost => "request_lost",
            Cause::BrakeApplied { .. } => "brake_applied",
            Cause::UnitCommandLost { .. } => "unit_command_lost",
            Cause::Standstill { .. } => "standstill",
            Cause::TrainFormed { .. } => "train_formed",
            Cause::FormationRefused { .. } => "formation_refused",
            Cause::UnitChangedInMotion { .. } => "unit_changed_in_motion",
            Cause::TrainTaken { .. } => "train_taken",
        }
    }

    /// A reaction to a failure: not the driver's own EB, not a recovery, not the motion's
    /// milestones.
    pub fn is_safety(&self) -> bool {
        match self {
            Cause::EbLatched { why } => *why != Latch::Handle,
            Cause::NodeMissing { missing, .. } => *missing,
            Cause::NodeFault { faulty, .. } => *faulty,
            Cause::UnitCommandLost { lost, .. } => *lost,
            c => Self::SAFETY_NAMES.contains(&c.name()),
        }
    }
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::BusOff => f.write_str("bus-off reported by the controller"),
            Cause::EbLatched { why } => write!(f, "EB latched ({why:?})"),
            Cause::EbReleased => f.write_str("EB released at standstill"),
            Cause::DriverLost => f.write_str("DriverCommand lost"),
            Cause::NodeMissing { node, missing } => {
                write!(
                    f,
                    "node {node} {}",
                    if *missing { "missing" } else { "back" }
                )
            }
            Cause::NodeFault { node, faulty } => {
                let what = if *faulty {
                    "reports FAULT"
                } else {
                    "recovered"
                };
                write!(f, "node {node} {what}")
            }
            Cause::CommandLost => f.write_str("BrakeCommand lost, EB latched (pneumatic only)"),
            Cause::LocalEbReleased => f.write_str("local EB released at standstill"),
            Cause::FeedbackLost { car } => write!(f, "feedback of car {car} lost"),
            Cause::ConverterFault => f.write_str("converter FAULT"),
            Cause::RequestLost => f.write_str("request lost, electric brake off"),
            Cause::BrakeApplied { level } => write!(f, "brake applied ({level}), motion starts"),
            Cause::UnitCommandLost { first_car, lost } => {
                let what = if *lost {
                    "command lost, emergency pressure"
                } else {
                    "command back"
                };
                write!(f, "unit at car {first_car} {what}")
            }
            Cause::Standstill { x_m } => write!(f, "standstill after {x_m:.1} m"),
            Cause::TrainFormed { consist, nodes } => {
                write!(f, "train formed: {consist} (EBCU nodes {nodes:?})")
            }
            Cause::FormationRefused { why } => write!(f, "train not formed: {why}"),
            Cause::UnitChangedInMotion { node } => {
                write!(
                    f,
                    "node {node} joined or left in motion: a fault, no re-formation"
                )
            }
            Cause::TrainTaken { consist } => write!(f, "took train {consist}, at v0"),
        }
    }
}

/// One state change of one role, at a tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoleEvent {
    pub k: Tick,
    /// Node time of the tick, s.
    pub t_s: f64,
    pub role: RoleId,
    #[serde(flatten)]
    pub cause: Cause,
}

impl fmt::Display for RoleEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "t={:.2} s: {}", self.t_s, self.cause)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::curves::BrakeLevel;

    #[test]
    fn names_are_the_reports_and_safety_is_a_reaction() {
        let all = [
            Cause::BusOff,
            Cause::EbLatched { why: Latch::Handle },
            Cause::EbLatched {
                why: Latch::DriverLost,
            },
            Cause::EbReleased,
            Cause::DriverLost,
            Cause::NodeMissing {
                node: RoleId::Ccu,
                missing: true,
            },
            Cause::NodeFault {
                node: RoleId::Tcu(2),
                faulty: false,
            },
            Cause::CommandLost,
            Cause::LocalEbReleased,
            Cause::FeedbackLost { car: 2 },
            Cause::ConverterFault,
            Cause::RequestLost,
            Cause::BrakeApplied {
                level: BrakeLevel::Emergency,
            },
            Cause::UnitCommandLost {
                first_car: 1,
                lost: true,
            },
            Cause::Standstill { x_m: 1.0 },
            Cause::TrainFormed {
                consist: "TM+MMT".into(),
                nodes: vec![16, 17],
            },
            Cause::FormationRefused {
                why: super::super::inauguration::Refusal::NoUnits,
            },
            Cause::UnitChangedInMotion { node: 17 },
            Cause::TrainTaken {
                consist: "TM".into(),
            },
        ];
        for c in &all {
            let v = serde_json::to_value(c).unwrap();
            assert_eq!(v["cause"], c.name(), "{c:?}");
        }
        let safety: Vec<bool> = all.iter().map(Cause::is_safety).collect();
        assert_eq!(
            safety,
            [
                true, false, true, false, true, true, false, true, false, true, true, true, false,
                true, false, false, false, true, false
            ]
        );
    }
}
