//! The generated per-family modules: each family's IDs by instance, cycle, signal indices,
//! LSBs, ranges and `VAL_` tables as enums.

use super::*;

pub(super) fn family_of(name: &str) -> String {
    name.split('_').next().unwrap_or(name).to_string()
}

/// `SAFE_STATE` → `SafeState`, `1N` → `N1`, `REL` → `Rel`.
fn variant(desc: &str) -> String {
    let digits: String = desc.chars().take_while(char::is_ascii_digit).collect();
    let rest = &desc[digits.len()..];
    let mut out = String::new();
    for part in rest.split('_').filter(|p| !p.is_empty()) {
        let mut cs = part.chars();
        if let Some(c) = cs.next() {
            out.push(c.to_ascii_uppercase());
            out.extend(cs.map(|c| c.to_ascii_lowercase()));
        }
    }
    out + &digits
}

pub(super) fn value_table<'a>(
    dbc: &'a Dbc,
    id: MessageId,
    signal: &str,
) -> Option<&'a Vec<ValDescription>> {
    dbc.value_descriptions.iter().find_map(|v| match v {
        ValueDescription::Signal {
            message_id,
            name,
            value_descriptions,
        } if *message_id == id && name == signal => Some(value_descriptions),
        _ => None,
    })
}

/// The IDs of a family's instances, grouped by the letters of their suffix: `UnitBrakeCommand_03`
/// goes to `IDS`, `NodeStatus_EBCU02` to `EBCU_IDS`, and a lone `NodeStatus_CCU` is `CCU_ID`.
fn instance_ids(out: &mut String, members: &[&can_dbc::Message]) {
    let mut groups: Vec<(String, bool, Vec<u32>)> = Vec::new();
    for m in members {
        let suffix = m.name.split_once('_').map_or("", |(_, s)| s);
        let letters: String = suffix.chars().filter(|c| !c.is_ascii_digit()).collect();
        let numbered = suffix.chars().any(|c| c.is_ascii_digit());
        match groups.iter_mut().find(|g| g.0 == letters) {
            Some(g) => g.2.push(m.id.raw()),
            None => groups.push((letters, numbered, vec![m.id.raw()])),
        }
    }
    for (letters, numbered, ids) in groups {
        let prefix = if letters.is_empty() {
            String::new()
        } else {
            format!("{}_", letters.to_uppercase())
        };
        if numbered || letters.is_empty() {
            let list: Vec<String> = ids.iter().map(|i| format!("{i:#05x}")).collect();
            let _ = writeln!(
                out,
                "    /// Instance n (from 1) is `{prefix}IDS[n - 1]`.\n    pub const {prefix}IDS: &[u32] = &[{}];",
                list.join(", ")
            );
        } else if let Some(id) = ids.first() {
            let _ = writeln!(out, "    pub const {prefix}ID: u32 = {id:#05x};");
        }
    }
}

fn family_module(out: &mut String, dbc: &Dbc, family: &str, members: &[&can_dbc::Message]) {
    let Some(m) = members.first() else { return };
    let _ = writeln!(
        out,
        "\n/// The {family} messages: IDs, cycle, signal indices, LSBs, ranges and value tables.\npub mod {} {{",
        snake(family)
    );
    let _ = writeln!(out, "    pub const FIRST_ID: u32 = {:#05x};", m.id.raw());
    instance_ids(out, members);
    let (signals, _) = split(m);
    let _ = writeln!(out, "    pub const DLC: u8 = {};", m.size);
    let _ = writeln!(out, "    pub const SIGNALS: usize = {};", signals.len());
    let cycle = attr_int(dbc, m.id, "GenMsgCycleTime").unwrap_or(0);
    let tick = attr_int(dbc, m.id, "EmuTickMultiple").unwrap_or(0);
    let _ = writeln!(
        out,
        "    /// `GenMsgCycleTime`, ms.\n    pub const CYCLE_MS: u32 = {cycle};"
    );
    let _ = writeln!(
        out,
        "    /// `EmuTickMultiple`: sent every N ticks (0: a fixed `CYCLE_MS`).\n    pub const TICK_MULTIPLE: u32 = {tick};"
    );
    let mut lsb = String::new();
    let mut max = String::new();
    let mut min = String::new();
    for (i, sg) in signals.iter().enumerate() {
        let name = snake(&sg.name).to_uppercase();
        let _ = writeln!(out, "    pub const {name}: usize = {i};");
        let _ = writeln!(lsb, "        pub const {name}: f64 = {:?};", sg.factor);
        let _ = writeln!(max, "        pub const {name}: f64 = {:?};", num(&sg.max));
        let _ = writeln!(min, "        pub const {name}: f64 = {:?};", num(&sg.min));
    }
    let _ = writeln!(
        out,
        "    /// Each signal's resolution (the DBC factor).\n    pub mod lsb {{\n{lsb}    }}"
    );
    let _ = writeln!(
        out,
        "    /// Each signal's largest physical value.\n    pub mod max {{\n{max}    }}"
    );
    let _ = writeln!(
        out,
        "    /// Each signal's smallest physical value.\n    pub mod min {{\n{min}    }}"
    );
    for sg in &signals {
        if let Some(vals) = value_table(dbc, m.id, &sg.name) {
            value_enum(out, &sg.name, vals);
        }
    }
    let _ = writeln!(out, "}}");
}

fn value_enum(out: &mut String, signal: &str, vals: &[ValDescription]) {
    let mut variants = String::new();
    let mut from = String::new();
    let mut names = String::new();
    let mut all = Vec::new();
    for v in vals {
        let var = variant(&v.description);
        let _ = writeln!(
            variants,
            "        /// `{}`\n        {var} = {},",
            v.description, v.id
        );
        let _ = writeln!(from, "                {} => Some(Self::{var}),", v.id);
        let _ = writeln!(names, "                Self::{var} => {:?},", v.description);
        all.push(format!("Self::{var}"));
    }
    let _ = writeln!(
        out,
        r#"    /// The `VAL_` table of `{signal}`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
    #[repr(u8)]
    pub enum {signal} {{
{variants}    }}
    impl {signal} {{
        pub const ALL: &[{signal}] = &[{all}];
        /// The raw code.
        pub const fn raw(self) -> u8 {{
            self as u8
        }}
        /// The code as the physical value the codec takes (factor 1, offset 0).
        pub fn phys(self) -> f64 {{
            f64::from(self as u8)
        }}
        pub const fn from_raw(raw: i64) -> Option<Self> {{
            match raw {{
{from}                _ => None,
            }}
        }}
        /// A decoded physical value, rounded to the nearest code.
        pub fn from_phys(v: f64) -> Option<Self> {{
            if v.is_finite() {{ Self::from_raw(v.round() as i64) }} else {{ None }}
        }}
        /// The DBC's name of the code.
        pub const fn name(self) -> &'static str {{
            match self {{
{names}            }}
        }}
    }}"#,
        all = all.join(", ")
    );
}

/// Per family (`CarBrakeStatus_05` → `car_brake_status`): its IDs, cycle, each signal's index
/// in the DBC order, LSB and range, and its value tables as enums, so that code names IDs,
/// signals and codes the compiler checks against the DBC.
pub(super) fn family_modules(out: &mut String, dbc: &Dbc) {
    let mut seen: Vec<String> = Vec::new();
    for m in &dbc.messages {
        let family = family_of(&m.name);
        let members: Vec<&can_dbc::Message> = dbc
            .messages
            .iter()
            .filter(|o| family_of(&o.name) == family)
            .collect();
        if members
            .iter()
            .any(|o| o.signals != m.signals || o.size != m.size)
        {
            fail(format!("{family}: its messages differ in layout"));
        }
        if seen.contains(&family) {
            continue;
        }
        seen.push(family.clone());
        family_module(out, dbc, &family, &members);
    }
}
