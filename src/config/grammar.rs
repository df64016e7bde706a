//! The grammar a person writes a role, a node time, a fault, a stall and a babbler in:
//! `--fault`, `--stall` and `--babble` on the command line, a scenario's `fault = [...]`. The
//! node and the harness take the parsed [`FaultSpec`], [`StallSpec`] and [`BabbleSpec`]; they know
//! no text.

use crate::harness::babble::BabbleSpec;
use crate::harness::lateness::StallSpec;
use crate::node::RoleId;
use crate::node::plan::{FaultMode, FaultSpec};
use crate::wire::MessageDef;
use thiserror::Error;

pub const FAULT: &str = "ROLE[:INDEX]@TIME[s][:silent|:fault], e.g. tcu:3@20s or ccu@20s";
pub const STALL: &str = "ROLE[:INDEX]@TIME[s]:MS or all@TIME[s]:MS, e.g. ccu@5s:100";
pub const BABBLE: &str = "MESSAGE[:RATE][@FROM], e.g. BrakeCommand:1000@2s";

/// A text that does not fit its grammar: the text, why, and the grammar.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("`{text}`: {why}; expected {grammar}")]
pub struct SpecError {
    pub text: String,
    pub why: &'static str,
    pub grammar: &'static str,
}

fn named_role(name: &str, index: Option<usize>) -> Result<RoleId, &'static str> {
    match (name.to_ascii_lowercase().as_str(), index) {
        ("driver", None) => Ok(RoleId::Driver),
        ("ccu", None) => Ok(RoleId::Ccu),
        ("vehicle", None) => Ok(RoleId::Vehicle),
        ("ebcu", Some(u)) if u >= 1 => Ok(RoleId::Ebcu(u)),
        ("tcu", Some(c)) if c >= 1 => Ok(RoleId::Tcu(c)),
        ("ebcu" | "tcu", _) => Err("ebcu and tcu need an index (unit or car number, from 1)"),
        _ => Err("unknown role"),
    }
}

/// `TIME[s]`: node time from 0 to a day, s.
pub fn node_time(t: &str) -> Result<f64, &'static str> {
    let t: f64 = t
        .trim_end_matches('s')
        .parse()
        .map_err(|_| "the time is not a number of seconds")?;
    if t.is_finite() && (0.0..=86_400.0).contains(&t) {
        Ok(t)
    } else {
        Err("the time is from 0 to 86400 s")
    }
}

/// `ROLE[:INDEX]`: `driver`, `ccu`, `vehicle`, `ebcu:U`, `tcu:C`.
pub fn role_of(who: &str) -> Result<RoleId, &'static str> {
    match who.split_once(':') {
        Some((n, i)) => named_role(n, Some(i.parse().map_err(|_| "the index is not a number")?)),
        None => named_role(who, None),
    }
}

/// `ROLE[:INDEX]@TIME[s][:silent|:fault]`, e.g. `tcu:3@20s` (the TCU of car 3 reports FAULT
/// from 20 s on node time), `ccu@20s` (the CCU falls silent), `ebcu:2@5s:silent`.
/// A TCU fails as `fault` unless told `silent`; every other role falls silent.
pub fn fault(s: &str) -> Result<FaultSpec, SpecError> {
    let bad = |why| SpecError {
        text: s.into(),
        why,
        grammar: FAULT,
    };
    let (who, rest) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
    let (time, mode) = match rest.split_once(':') {
        Some((t, m)) => (t, Some(m)),
        None => (rest, None),
    };
    let at_s = node_time(time).map_err(bad)?;
    let role = role_of(who).map_err(bad)?;
    let mode = match (mode, role) {
        (Some("silent"), _) => FaultMode::Silent,
        (Some("fault"), RoleId::Tcu(_)) => FaultMode::Fault,
        (Some("fault"), _) => {
            return Err(bad("only a TCU can report FAULT; other roles fall silent"));
        }
        (Some(_), _) => return Err(bad("the mode is `silent` or `fault`")),
        (None, RoleId::Tcu(_)) => FaultMode::Fault,
        (None, _) => FaultMode::Silent,
    };
    Ok(FaultSpec { role, at_s, mode })
}

/// `ROLE[:INDEX]@TIME[s]:MS` or `all@TIME[s]:MS`: a role (or every role) that misses its
/// ticks for MS milliseconds from TIME, as on a host that stalls.
pub fn stall(s: &str) -> Result<StallSpec, SpecError> {
    let bad = |why| SpecError {
        text: s.into(),
        why,
        grammar: STALL,
    };
    let (who, rest) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
    let (time, ms) = rest.split_once(':').ok_or_else(|| bad("no `:MS`"))?;
    let at_s = node_time(time).map_err(bad)?;
    let ms: f64 = ms
        .parse()
        .map_err(|_| bad("the stall is not a number of milliseconds"))?;
    if !(ms.is_finite() && (1e-3..=600_000.0).contains(&ms)) {
        return Err(bad("the stall is from 0.001 to 600000 ms"));
    }
    let who = if who.eq_ignore_ascii_case("all") {
        None
    } else {
        Some(role_of(who).map_err(bad)?)
    };
    Ok(StallSpec { who, at_s, ms })
}

/// `MESSAGE[:RATE][@FROM[s]]`: a DBC message name or an 11-bit ID (`0x100`, `256`), frames
/// a second (1 to 10 000, default 1 000), and the node time it starts at (default 0 s).
pub fn babble(s: &str) -> Result<BabbleSpec, SpecError> {
    let bad = |why| SpecError {
        text: s.into(),
        why,
        grammar: BABBLE,
    };
    let (head, from) = s.split_once('@').unwrap_or((s, "0"));
    let (name, rate) = head.split_once(':').unwrap_or((head, "1000"));
    let from_s: f64 = (from.strip_suffix('s').unwrap_or(from).parse())
        .map_err(|_| bad("the start is not a time in s"))?;
    if !(from_s.is_finite() && from_s >= 0.0) {
        return Err(bad("the start must be 0 s or later"));
    }
    let rate_hz: f64 = rate.parse().map_err(|_| bad("the rate is not a number"))?;
    if !(1.0..=10_000.0).contains(&rate_hz) {
        return Err(bad("the rate must be 1 to 10000 frames/s"));
    }
    let id = match MessageDef::by_name(name) {
        Some(m) => m.id,
        None => eleven_bit_id(name)
            .ok_or_else(|| bad("the message is neither one of the DBC nor an 11-bit ID"))?,
    };
    let dlc = MessageDef::by_id(id).map_or(8, |m| m.dlc);
    Ok(BabbleSpec {
        id,
        dlc,
        rate_hz,
        from_s,
    })
}

fn eleven_bit_id(s: &str) -> Option<u32> {
    let id = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(h) => u32::from_str_radix(h, 16).ok()?,
        None => s.parse().ok()?,
    };
    (id <= 0x7FF).then_some(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_and_stalls_read_as_written_and_a_bad_one_says_why() {
        let f = fault("tcu:3@20s").unwrap();
        assert_eq!(
            (f.role, f.at_s, f.mode),
            (RoleId::Tcu(3), 20.0, FaultMode::Fault)
        );
        let f = fault("ccu@12.5").unwrap();
        assert_eq!((f.role, f.mode), (RoleId::Ccu, FaultMode::Silent));
        assert_eq!(fault("ebcu:2@5s:silent").unwrap().role, RoleId::Ebcu(2));
        let bad = [
            "tcu@3s",
            "ccu",
            "ccu@x",
            "vehicle@1:fault",
            "pump@1",
            "tcu:0@1",
        ];
        for b in bad {
            assert!(fault(b).is_err(), "{b}");
        }
        let e = fault("vehicle@1:fault").unwrap_err();
        assert_eq!(e.text, "vehicle@1:fault");
        assert_eq!(
            e.why,
            "only a TCU can report FAULT; other roles fall silent"
        );
        let st = stall("ebcu:2@5s:100").unwrap();
        assert_eq!(
            (st.who, st.at_s, st.ms),
            (Some(RoleId::Ebcu(2)), 5.0, 100.0)
        );
        assert!(stall("all@1:50").unwrap().holds(RoleId::Vehicle));
        for b in ["ccu@5", "ccu@5:-1", "ccu@x:10", "pump@1:10", "all@1:nan"] {
            assert!(stall(b).is_err(), "{b}");
        }
        assert!(stall("ccu@5").unwrap_err().to_string().contains(STALL));
    }

    #[test]
    fn babblers_are_read_or_refused_by_name() {
        let s = babble("BrakeCommand").unwrap();
        assert_eq!(
            (s.id, s.dlc, s.rate_hz, s.from_s),
            (crate::wire::sig::brake_command::FIRST_ID, 12, 1000.0, 0.0)
        );
        let s = babble("0x7AB:50@2.5s").unwrap();
        assert_eq!((s.id, s.dlc, s.rate_hz, s.from_s), (0x7AB, 8, 50.0, 2.5));
        for bad in [
            "NoSuch",
            "0x800",
            "BrakeCommand:0",
            "BrakeCommand:1e9",
            "BrakeCommand@-1",
            "BrakeCommand@nan",
            "BrakeCommand:x",
        ] {
            let e = babble(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("expected MESSAGE"), "{e}");
        }
    }
}
