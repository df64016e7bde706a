//! The scenario file (TOML): a driver's timeline, the faults to inject, and the expectations
//! that the run is judged by; checked like the parameter file.

use super::error::ConfigError;
use super::expect::{Check, Expectation};
use crate::model::error::FieldError;
use crate::node::plan::FaultSpec;
use crate::node::scenario::{Scenario, Setting};
use serde::Deserialize;

/// A scenario as a rig runs it.
#[derive(Debug, Clone)]
pub struct ScenarioFile {
    pub scenario: Scenario,
    pub faults: Vec<FaultSpec>,
    pub expect: Vec<Expectation>,
    /// The rail's patches (`[[adhesion.section]]`), added to the parameter set's.
    pub rail: Vec<super::params::SectionParams>,
    /// The train its expectations were written for (`[train]`), if it names one.
    pub train: Option<Train>,
    /// (unit slot, node time s) of each unit coupled and uncoupled (`couple`, `uncouple`).
    pub couples: Vec<(usize, f64)>,
    pub uncouples: Vec<(usize, f64)>,
}

/// `[train]`: the parameter set and the speed a scenario's expectations assume (its level is
/// its steps'). `run --scenario` takes them, and refuses a command line that says otherwise.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Train {
    pub preset: Option<String>,
    /// A parameter file, relative to the scenario file's folder.
    pub config: Option<std::path::PathBuf>,
    pub consist: Option<String>,
    pub v0_kmh: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    #[serde(default)]
    description: String,
    end_s: f64,
    step: Vec<Setting>,
    #[serde(default)]
    fault: Vec<String>,
    #[serde(default)]
    couple: Vec<String>,
    #[serde(default)]
    uncouple: Vec<String>,
    #[serde(default)]
    expect: Vec<toml::Table>,
    #[serde(default)]
    adhesion: Option<RailPatches>,
    #[serde(default)]
    train: Option<Train>,
}

/// `[[adhesion.section]]` in a scenario: stretches of line with their own adhesion, as the
/// parameter file writes them; they turn the run's `[adhesion]` on.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RailPatches {
    section: Vec<super::params::SectionParams>,
}

/// A character that changes how a line reads without showing: a control character, or a
/// bidirectional override (U+202E would print a `PASS` line backwards).
fn hidden(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

const KINDS: &str = "stop_distance, stop_time, eb_latched, reaches, e2e, safety_events, signal";

fn expectation(text: &str, i: usize, mut t: toml::Table) -> Result<Expectation, ConfigError> {
    let field = |f: &str| format!("expect[{i}].{f}");
    let name = match t.remove("name") {
        None => None,
        // A name is a JUnit test case's and a line of the text report: one printable line.
        Some(toml::Value::String(s)) if !s.trim().is_empty() && !s.chars().any(hidden) => Some(s),
        Some(v) => {
            return Err(FieldError::new(
                field("name"),
                v.to_string().escape_debug(),
                "a name (a non-empty string without control characters or direction overrides)",
            )
            .into());
        }
    };
    let kind = t
        .get("kind")
        .and_then(|k| k.as_str())
        .unwrap_or("?")
        .to_string();
    let check: Check = toml::Value::Table(t.clone())
        .try_into()
        .map_err(|e: toml::de::Error| match culprit(&t, &e) {
            Some(key) => ConfigError::Toml {
                field: Some(format!("expect[{i}] {key}")),
                line: line_of(text, i, &key),
                message: e.message().trim().to_string(),
            },
            None => FieldError::new(
                field("kind"),
                &kind,
                format!(
                    "a valid expectation: {}; kinds: {KINDS}",
                    e.message().trim()
                ),
            )
            .into(),
        })?;
    check
        .validate()
        .map_err(|why| FieldError::new(field("kind"), &kind, why.to_string()))?;
    Ok(Expectation {
        name: name.unwrap_or_else(|| format!("expect[{i}] {kind}")),
        check,
    })
}

/// The key an expectation's error is about: the unknown one TOML names, or the one whose
/// removal changes the error to its absence (a value of the wrong type).
fn culprit(t: &toml::Table, e: &toml::de::Error) -> Option<String> {
    let msg = e.message();
    if let Some(rest) = msg.split("unknown field `").nth(1) {
        return rest.split('`').next().map(str::to_string);
    }
    if msg.contains("missing field") {
        return None;
    }
    t.keys().filter(|k| *k != "kind").find_map(|k| {
        let mut u = t.clone();
        u.remove(k);
        match toml::Value::Table(u).try_into::<Check>() {
            Ok(_) => Some(k.clone()),
            Err(e2) if e2.message().contains(&format!("missing field `{k}`")) => Some(k.clone()),
            Err(_) => None,
        }
    })
}

/// The line (1-based) of `key` in the i-th `[[expect]]` table of the text, or the table's own.
fn line_of(text: &str, i: usize, key: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let head = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with("[[expect]]"))
        .nth(i)
        .map_or(0, |(n, _)| n);
    let body = lines.iter().enumerate().skip(head + 1);
    let body = body.take_while(|(_, l)| !l.trim_start().starts_with('['));
    body.filter(|(_, l)| l.split('=').next().map(str::trim) == Some(key))
        .map(|(n, _)| n + 1)
        .next()
        .unwrap_or(head + 1)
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
            super::grammar::fault(f).map_err(|e| {
                let why = format!("{}; expected {}", e.why, e.grammar);
                FieldError::new(format!("fault[{i}]"), f, why)
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    // A role fails once: a second fault for it would silently win or lose against the first.
    for (i, f) in faults.iter().enumerate() {
        if let Some(j) = faults.iter().take(i).position(|g| g.role == f.role) {
            return Err(FieldError::new(
                format!("fault[{i}]"),
                raw.fault.get(i).map_or("", String::as_str),
                format!("one fault a role (fault[{j}] is for the same role)"),
            )
            .into());
        }
    }
    let expect = raw
        .expect
        .into_iter()
        .enumerate()
        .map(|(i, t)| expectation(text, i, t))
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
    let couples = coupling("couple", &raw.couple, &scenario)?;
    let uncouples = coupling("uncouple", &raw.uncouple, &scenario)?;
    Ok(ScenarioFile {
        couples,
        uncouples,
        scenario,
        faults,
        expect,
        rail: raw.adhesion.map(|a| a.section).unwrap_or_default(),
        train: raw.train.map(check_train).transpose()?,
    })
}

/// `couple` / `uncouple`: `SLOT@TIME` entries, each at standstill as the timeline has it: after
/// a step that brakes, with the handle at REL (a change the run finds in motion is a fault).
fn coupling(key: &str, list: &[String], sc: &Scenario) -> Result<Vec<(usize, f64)>, ConfigError> {
    let mut out = Vec::with_capacity(list.len());
    for (i, e) in list.iter().enumerate() {
        let bad = |why: String| FieldError::new(format!("{key}[{i}]"), e, why);
        let (slot, t) = e
            .split_once('@')
            .ok_or_else(|| bad("SLOT@TIME, e.g. 3@45s".into()))?;
        let slot: usize = (slot.parse().ok())
            .filter(|s| (1..=16).contains(s))
            .ok_or_else(|| bad("a unit slot from 1 to 16, then @TIME".into()))?;
        let t = super::grammar::node_time(t).map_err(|w| bad(w.into()))?;
        let braked = sc.steps.iter().any(|s| s.t_s < t && s.level.is_braking());
        let (level, _) = sc.at(t);
        if t > sc.end_s || !braked || level.is_braking() {
            return Err(bad(format!(
                "a time at standstill, after a stop and its release, before end_s ({} s); at {t} s the desk commands {level}{}",
                sc.end_s,
                if braked { "" } else { " and nothing braked yet" },
            ))
            .into());
        }
        out.push((slot, t));
    }
    Ok(out)
}

fn check_train(t: Train) -> Result<Train, ConfigError> {
    if t.preset.is_some() && t.config.is_some() {
        return Err(FieldError::new(
            "[train] config",
            "given with preset",
            "one of preset or config",
        )
        .into());
    }
    if let Some(v) = t.v0_kmh.filter(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(FieldError::new("[train] v0_kmh", v, "a speed > 0 km/h").into());
    }
    Ok(t)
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
            (
                "kind = \"stop_distance\"\nbogus = 1\nmin_m = 1.0\nmax_m = 2.0\n",
                "`expect[0] bogus`, line 8",
            ),
            (
                "kind = \"stop_distance\"\nmin_m = \"500\"\nmax_m = 600.0\n",
                "`expect[0] min_m`, line 8",
            ),
            (
                "name = \"a\\nFAIL b\"\nkind = \"e2e\"\nclass = \"any\"\n",
                "without control characters",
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
