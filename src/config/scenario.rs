//! The scenario file (TOML): a driver's timeline, the faults to inject, and the expectations
//! that the run is judged by; checked like the parameter file.

use super::error::ConfigError;
use crate::analysis::verdict::{Check, Expectation};
use crate::model::error::FieldError;
use crate::node::plan::FaultSpec;
use crate::node::scenario::{Scenario, Step};
use serde::Deserialize;

/// A scenario as a rig runs it.
#[derive(Debug, Clone)]
pub struct ScenarioFile {
    pub scenario: Scenario,
    pub faults: Vec<FaultSpec>,
    pub expect: Vec<Expectation>,
    /// The rail's patches (`[[adhesion.section]]`), added to the parameter set's.
    pub rail: Vec<super::params::SectionParams>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    #[serde(default)]
    description: String,
    end_s: f64,
    step: Vec<Step>,
    #[serde(default)]
    fault: Vec<String>,
    #[serde(default)]
    expect: Vec<toml::Table>,
    #[serde(default)]
    adhesion: Option<RailPatches>,
}

/// `[[adhesion.section]]` in a scenario: stretches of line with their own adhesion, as the
/// parameter file writes them; they turn the run's `[adhesion]` on.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RailPatches {
    section: Vec<super::params::SectionParams>,
}

fn expectation(i: usize, mut t: toml::Table) -> Result<Expectation, ConfigError> {
    let field = |f: &str| format!("expect[{i}].{f}");
    let name = match t.remove("name") {
        None => None,
        Some(toml::Value::String(s)) if !s.trim().is_empty() => Some(s),
        Some(v) => {
            return Err(FieldError::new(field("name"), v, "a name (a non-empty string)").into());
        }
    };
    let kind = t
        .get("kind")
        .and_then(|k| k.as_str())
        .unwrap_or("?")
        .to_string();
    let check: Check = toml::Value::Table(t).try_into().map_err(|e: toml::de::Error| {
        FieldError::new(
            field("kind"),
            &kind,
            format!(
                "a valid expectation: {}; kinds: stop_distance, stop_time, eb_latched, reaches, e2e, safety_events, signal",
                e.message().trim()
            ),
        )
    })?;
    check
        .validate()
        .map_err(|why| FieldError::new(field("kind"), &kind, why))?;
    Ok(Expectation {
        name: name.unwrap_or_else(|| format!("expect[{i}] {kind}")),
        check,
    })
}

/// Parses and validates a scenario. Unknown keys and wrong types are errors that name the key.
pub fn parse_file(text: &str) -> Result<ScenarioFile, ConfigError> {
    let raw: Raw = toml::from_str(text).map_err(|e| ConfigError::toml(text, &e))?;
    let scenario = Scenario {
        description: raw.description,
        end_s: raw.end_s,
        steps: raw.step,
    };
    scenario.validate()?;
    let faults = raw
        .fault
        .iter()
        .enumerate()
        .map(|(i, f)| {
            FaultSpec::parse(f)
                .map_err(|e| FieldError::new(format!("fault[{i}]"), f, e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let expect = raw
        .expect
        .into_iter()
        .enumerate()
        .map(|(i, t)| expectation(i, t))
        .collect::<Result<Vec<_>, _>>()?;
    let mut names: Vec<&str> = expect.iter().map(|e| e.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(FieldError::new(
            "expect[].name",
            w[0],
            "names that differ (a JUnit test case each)",
        )
        .into());
    }
    Ok(ScenarioFile {
        scenario,
        faults,
        expect,
        rail: raw.adhesion.map(|a| a.section).unwrap_or_default(),
    })
}

/// The timeline alone.
pub fn parse(text: &str) -> Result<Scenario, ConfigError> {
    parse_file(text).map(|f| f.scenario)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::curves::BrakeLevel;

    #[test]
    fn timeline_and_errors() {
        let s = parse(
            "end_s = 30.0\n[[step]]\nt_s = 1.0\nlevel = \"4N\"\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n",
        )
        .unwrap();
        assert_eq!(s.at(0.5).0, BrakeLevel::Release);
        assert_eq!(s.at(1.0).0, BrakeLevel::Service(4));
        assert_eq!(s.at(29.0).0, BrakeLevel::Emergency);
        let e = parse("end_s = 30.0\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n[[step]]\nt_s = 2.0\nlevel = \"1N\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("step[1].t_s"), "{e}");
        assert!(parse("end_s = 1.0\n[[step]]\nt_s = 0.0\nlevel = \"9N\"\n").is_err());
    }

    const HEAD: &str =
        "end_s = 30.0\nfault = [\"tcu:3@20s\"]\n[[step]]\nt_s = 0.0\nlevel = \"7N\"\n";

    #[test]
    fn expectations_and_faults() {
        let f = parse_file(&format!(
            "{HEAD}[[expect]]\nkind = \"stop_distance\"\nmin_m = 300.0\nmax_m = 400.0\n\
             [[expect]]\nname = \"pressure\"\nkind = \"reaches\"\nsignal = \"CarBrakeStatus_03.CylinderPressure\"\n\
             at_least = 200.0\nafter = \"fault\"\nwithin_ms = 300\n\
             [[expect]]\nkind = \"signal\"\nsignal = \"BrakeCommand.Level\"\nequals = \"7N\"\nfrom_s = 1.0\n"
        ))
        .unwrap();
        assert_eq!(f.faults.len(), 1);
        assert_eq!(f.expect.len(), 3);
        assert_eq!(f.expect[0].name, "expect[0] stop_distance");
        assert_eq!(f.expect[1].name, "pressure");
    }

    #[test]
    fn a_bad_expectation_names_its_field() {
        for (body, says) in [
            ("kind = \"stop_distance\"\nmin_m = 3.0\n", "expect[0].kind"),
            (
                "kind = \"stop_distance\"\nmin_m = 3.0\nmax_m = 1.0\n",
                "min ≤ max",
            ),
            ("kind = \"teleport\"\n", "teleport"),
            (
                "kind = \"signal\"\nsignal = \"BrakeCommand.Lvl\"\nequals = 1\n",
                "no signal `Lvl`",
            ),
            (
                "kind = \"signal\"\nsignal = \"BrakeCommand.Level\"\nequals = \"9N\"\n",
                "REL",
            ),
            (
                "kind = \"eb_latched\"\nafter = \"lunch\"\nwithin_ms = 5\n",
                "driver_silent",
            ),
            ("kind = \"e2e\"\nclass = \"bad\"\n", "out_of_sequence"),
            (
                "kind = \"safety_events\"\nallowed = [\"standstill\"]\n",
                "not a safety event",
            ),
            ("kind = \"e2e\"\nclass = \"any\"\nextra = 1\n", "extra"),
            (
                "name = 3\nkind = \"e2e\"\nclass = \"any\"\n",
                "expect[0].name",
            ),
        ] {
            let e = parse_file(&format!("{HEAD}[[expect]]\n{body}"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{body}: {e}");
        }
        let e =
            parse_file("end_s = 1.0\nfault = [\"pump@1\"]\n[[step]]\nt_s = 0.0\nlevel = \"EB\"\n")
                .unwrap_err()
                .to_string();
        assert!(e.contains("fault[0]") && e.contains("unknown role"), "{e}");
    }
}
