//! A driver's timeline: from each `t_s` on, the brake handle is at `level` (and the emergency
//! loop as given). It is what the driver role plays onto the bus as DriverCommand frames, and
//! what `emu-brake scenario --to-candump` turns into a log for canplayer.

use crate::model::curves::BrakeLevel;
use crate::model::error::FieldError;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub description: String,
    /// The timeline's length, s: a log ends here.
    pub end_s: f64,
    #[serde(rename = "step")]
    pub steps: Vec<Setting>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setting {
    pub t_s: f64,
    pub level: BrakeLevel,
    /// The emergency loop, energised to release: false opens it (an emergency brake).
    #[serde(default = "closed")]
    pub loop_closed: bool,
}

fn closed() -> bool {
    true
}

impl Scenario {
    /// An EB application at t = 0, held for `end_s`.
    pub fn emergency(end_s: f64) -> Self {
        Self {
            description: "EB at t = 0".into(),
            end_s,
            steps: vec![Setting {
                t_s: 0.0,
                level: BrakeLevel::Emergency,
                loop_closed: true,
            }],
        }
    }

    /// A single level from t = 0.
    pub fn constant(level: BrakeLevel, end_s: f64) -> Self {
        Self {
            description: format!("{level} at t = 0"),
            end_s,
            steps: vec![Setting {
                t_s: 0.0,
                level,
                loop_closed: true,
            }],
        }
    }

    pub fn validate(&self) -> Result<(), FieldError> {
        if self.steps.is_empty() {
            return Err(FieldError::new("step", "[]", "at least one [[step]]"));
        }
        if !(self.end_s.is_finite() && self.end_s > 0.0 && self.end_s <= 86_400.0) {
            return Err(FieldError::new(
                "end_s",
                self.end_s,
                "a time above 0 and at most 86400 s",
            ));
        }
        let mut last = -1.0;
        for (i, s) in self.steps.iter().enumerate() {
            if !(s.t_s.is_finite() && s.t_s >= 0.0 && s.t_s > last && s.t_s <= self.end_s) {
                return Err(FieldError::new(
                    format!("step[{i}].t_s"),
                    s.t_s,
                    format!(
                        "a time ≥ 0 s, after the previous step's and at most end_s = {} s",
                        self.end_s
                    ),
                ));
            }
            last = s.t_s;
        }
        Ok(())
    }

    /// The handle and loop at `t`, to the µs; before the first step: released, loop closed.
    /// The steps are in time order (validated), so this is a binary search: a log of a long
    /// timeline is linear in its frames (it was quadratic).
    pub fn at(&self, t: f64) -> (BrakeLevel, bool) {
        let us = |t: f64| (t * 1e6).round() as i64;
        let n = self.steps.partition_point(|s| us(s.t_s) <= us(t));
        n.checked_sub(1)
            .and_then(|i| self.steps.get(i))
            .map_or((BrakeLevel::Release, true), |s| (s.level, s.loop_closed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The binary search gives what a scan of the steps gives, at and between the steps.
        #[test]
        fn at_is_the_last_step_at_or_before_t(
            gaps in proptest::collection::vec(0u32..3_000, 0..60),
            probes in proptest::collection::vec(0u32..200_000, 1..40),
        ) {
            let mut t = 0.0;
            let steps: Vec<Setting> = gaps
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    t += f64::from(*g) / 1000.0;
                    Setting { t_s: t, level: BrakeLevel::Service((i % 7 + 1) as u8), loop_closed: i % 5 != 0 }
                })
                .collect();
            let s = Scenario { description: String::new(), end_s: t + 1.0, steps };
            let us = |t: f64| (t * 1e6).round() as i64;
            for p in probes {
                let t = f64::from(p) / 1000.0;
                let scan = s
                    .steps
                    .iter()
                    .take_while(|x| us(x.t_s) <= us(t))
                    .last()
                    .map_or((BrakeLevel::Release, true), |x| (x.level, x.loop_closed));
                proptest::prop_assert_eq!(s.at(t), scan, "t = {}", t);
            }
        }
    }
}
