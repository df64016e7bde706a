//! A driver's timeline: from each `t_s` on, the brake handle is at `level` (and the emergency
//! loop as given). It is what the driver role plays onto the bus as DriverCommand frames, and
//! what `emu-brake scenario --to-candump` turns into a log for canplayer.

use crate::curves::BrakeLevel;
use crate::error::{ConfigError, FieldError};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub description: String,
    /// The timeline's length, s: a log ends here.
    pub end_s: f64,
    #[serde(rename = "step")]
    pub steps: Vec<Step>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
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
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let s: Scenario = toml::from_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// An EB application at t = 0, held for `end_s`.
    pub fn emergency(end_s: f64) -> Self {
        Self {
            description: "EB at t = 0".into(),
            end_s,
            steps: vec![Step {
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
            steps: vec![Step {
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

    /// The handle and loop at `t`; before the first step: released, loop closed.
    pub fn at(&self, t: f64) -> (BrakeLevel, bool) {
        self.steps
            .iter()
            .take_while(|s| s.t_s <= t + 1e-9)
            .last()
            .map_or((BrakeLevel::Release, true), |s| (s.level, s.loop_closed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timeline_and_errors() {
        let s = Scenario::from_toml(
            "end_s = 30.0\n[[step]]\nt_s = 1.0\nlevel = \"4N\"\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n",
        )
        .unwrap();
        assert_eq!(s.at(0.5).0, BrakeLevel::Release);
        assert_eq!(s.at(1.0).0, BrakeLevel::Service(4));
        assert_eq!(s.at(29.0).0, BrakeLevel::Emergency);
        let e = Scenario::from_toml("end_s = 30.0\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n[[step]]\nt_s = 2.0\nlevel = \"1N\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("step[1].t_s"), "{e}");
        assert!(Scenario::from_toml("end_s = 1.0\n[[step]]\nt_s = 0.0\nlevel = \"9N\"\n").is_err());
    }
}
