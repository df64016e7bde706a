//! Generates the wire tables from `dbc/emu_brake.dbc` (parsed with can-dbc): every message, its
//! signals, cycle times, E2E Data IDs and value tables. The codec in `src/wire` packs and
//! unpacks frames only through these tables, so the DBC is the one source of truth for the wire.

use can_dbc::{
    AttributeValue, ByteOrder, Comment, Dbc, MessageId, MultiplexIndicator, NumericValue,
    ValDescription, ValueDescription, ValueType,
};
use std::fmt::Write as _;

// The raw limits the generated tables hold, computed by the very functions the codec uses.
#[path = "src/wire/limits.rs"]
mod limits;

const DBC: &str = "dbc/emu_brake.dbc";

fn num(v: &NumericValue) -> f64 {
    match v {
        NumericValue::Uint(u) => *u as f64,
        NumericValue::Int(i) => *i as f64,
        NumericValue::Double(d) => *d,
    }
}

fn attr_int(dbc: &Dbc, id: MessageId, name: &str) -> Option<i64> {
    match dbc.message_attribute(id, name)? {
        AttributeValue::Uint(u) => Some(*u as i64),
        AttributeValue::Int(i) => Some(*i),
        AttributeValue::Double(d) => Some(*d as i64),
        AttributeValue::String(_) => None,
    }
}

/// A message's data signals, and where its SecOC trailer starts (the `SecOC_Freshness` and
/// `SecOC_MAC` signals, which must be its last 8 bytes: 16 bits of freshness, a 48-bit MAC).
fn split(m: &can_dbc::Message) -> (Vec<&can_dbc::Signal>, Option<u64>) {
    let (auth, data): (Vec<_>, Vec<_>) =
        m.signals.iter().partition(|s| s.name.starts_with("SecOC_"));
    if auth.is_empty() {
        if m.size > 8 {
            fail(format!(
                "{}: a frame of more than 8 bytes is an authenticated one",
                m.name
            ));
        }
        return (data, None);
    }
    let at = m.size.saturating_sub(8);
    let want = [
        ("SecOC_Freshness", at * 8, 16),
        ("SecOC_MAC", at * 8 + 16, 48),
    ];
    let laid = |(n, start, size): (&str, u64, u64)| {
        auth.iter()
            .any(|s| s.name == n && s.start_bit == start && s.size == size)
    };
    if auth.len() != 2 || !want.into_iter().all(laid) || !(12..=16).contains(&m.size) {
        fail(format!(
            "{}: the SecOC trailer is SecOC_Freshness (16 bits) then SecOC_MAC (48 bits), the last 8 bytes of a 12- or 16-byte frame",
            m.name
        ));
    }
    if let Some(s) = data.iter().find(|s| s.start_bit + s.size > at * 8) {
        fail(format!(
            "{}.{}: reaches into the SecOC trailer",
            m.name, s.name
        ));
    }
    (data, Some(at))
}

/// `ElectricBrakeFeedback` → `electric_brake_feedback`, `E2E_CRC` → `e2e_crc`.
fn snake(name: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() {
            let prev_lower = i > 0 && chars[i - 1].is_ascii_lowercase();
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_ascii_lowercase());
            if i > 0
                && chars[i - 1] != '_'
                && (prev_lower || (next_lower && chars[i - 1].is_ascii_uppercase()))
            {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(*c);
        }
    }
    out
}

fn family_of(name: &str) -> String {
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

fn value_table<'a>(dbc: &'a Dbc, id: MessageId, signal: &str) -> Option<&'a Vec<ValDescription>> {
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

fn fail(msg: String) -> ! {
    panic!("{DBC}: {msg}");
}

/// A signal's bits, signedness and the raws that pass its plausibility.
fn raw_of(s: &can_dbc::Signal) -> (u32, bool, (i64, i64)) {
    let signed = s.value_type == ValueType::Signed;
    let len = s.size as u32;
    let raw = limits::raw_bounds(len, signed, s.factor, s.offset, num(&s.min), num(&s.max));
    (len, signed, raw)
}

fn signal_def(dbc: &Dbc, m: &can_dbc::Message, s: &can_dbc::Signal) -> String {
    if s.multiplexer_indicator != MultiplexIndicator::Plain {
        fail(format!("{}.{}: multiplexing is not used", m.name, s.name));
    }
    if s.byte_order != ByteOrder::LittleEndian {
        fail(format!(
            "{}.{}: only little-endian (@1) signals are used",
            m.name, s.name
        ));
    }
    let table = value_table(dbc, m.id, &s.name);
    if table.is_some() && (s.factor != 1.0 || s.offset != 0.0) {
        fail(format!(
            "{}.{}: a signal with a value table has factor 1 and offset 0",
            m.name, s.name
        ));
    }
    let choices = table
        .map(|vs| {
            vs.iter()
                .map(|v| format!("({}, {:?})", v.id, v.description))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default();
    let comment = dbc
        .comments
        .iter()
        .find_map(|c| match c {
            Comment::Signal {
                message_id,
                name,
                comment,
            } if *message_id == m.id && *name == s.name => Some(comment.clone()),
            _ => None,
        })
        .unwrap_or_default();
    let (len, signed, (raw_min, raw_max)) = raw_of(s);
    let enc = |phys: f64| limits::to_raw(len, signed, s.factor, s.offset, phys);
    let (enc_min, enc_max) = (enc(num(&s.min)), enc(num(&s.max)));
    format!(
        "        SignalDef {{ name: {:?}, start: {}, len: {}, mask: {:#x}, signed: {signed}, factor: {:?}, offset: {:?}, min: {:?}, max: {:?}, raw_min: {raw_min}, raw_max: {raw_max}, enc_min: {enc_min}, enc_max: {enc_max}, unit: {:?}, choices: &[{choices}], comment: {comment:?} }},\n",
        s.name,
        s.start_bit,
        s.size,
        limits::mask(len),
        s.factor,
        s.offset,
        num(&s.min),
        num(&s.max),
        s.unit,
    )
}

/// The nodes that receive any of a message's signals (`Vector__XXX`, nobody, left out).
fn receivers(m: &can_dbc::Message) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in &m.signals {
        for r in &s.receivers {
            if r != "Vector__XXX" && !out.contains(r) {
                out.push(r.clone());
            }
        }
    }
    out
}

/// The `MESSAGES` table: each message's signals as a const, and its row.
fn message_table(out: &mut String, dbc: &Dbc) {
    let mut messages = String::new();
    let mut index = vec![u8::MAX; 2048];
    for (mi, m) in dbc.messages.iter().enumerate() {
        let MessageId::Standard(id) = m.id else {
            fail(format!("{}: only 11-bit IDs are used", m.name));
        };
        match (index.get_mut(usize::from(id)), u8::try_from(mi)) {
            (Some(slot), Ok(i)) if i < u8::MAX => *slot = i,
            _ => fail(format!(
                "{}: more than 254 messages, or an ID past 0x7FF",
                m.name
            )),
        }
        let (signals, trailer) = split(m);
        let sigs: String = signals.iter().map(|s| signal_def(dbc, m, s)).collect();
        let fd = matches!(attr_int(dbc, m.id, "VFrameFormat"), Some(14 | 15));
        if fd != (m.size > 8) {
            fail(format!(
                "{}: VFrameFormat StandardCAN_FD is the frames of more than 8 bytes",
                m.name
            ));
        }
        let secoc = trailer.map_or("None".to_string(), |t| format!("Some({t})"));
        let comment = dbc
            .comments
            .iter()
            .find_map(|c| match c {
                Comment::Message { id, comment } if *id == m.id => Some(comment.clone()),
                _ => None,
            })
            .unwrap_or_default();
        let cycle = attr_int(dbc, m.id, "GenMsgCycleTime").unwrap_or(0);
        let tick = attr_int(dbc, m.id, "EmuTickMultiple").unwrap_or(0);
        let delay = attr_int(dbc, m.id, "GenMsgStartDelayTime").unwrap_or(0);
        let data_id = attr_int(dbc, m.id, "EmuE2EDataId")
            .map_or("None".to_string(), |d| format!("Some({d})"));
        let _ = writeln!(out, "const SIGNALS_{mi}: &[SignalDef] = &[\n{sigs}];");
        let _ = writeln!(
            messages,
            "    MessageDef {{ id: {id:#05x}, name: {:?}, dlc: {}, fd: {fd}, secoc: {secoc}, reserved: {:#018x}, ranged: {:#x}, transmitter: {:?}, receivers: &{:?}, cycle_ms: {cycle}, tick_multiple: {tick}, start_delay_ms: {delay}, e2e_data_id: {data_id}, comment: {:?}, signals: SIGNALS_{mi} }},",
            m.name,
            m.size,
            limits::reserved(
                trailer.unwrap_or(m.size) as u32,
                signals.iter().map(|s| (s.start_bit as u32, s.size as u32))
            ),
            limits::ranged(signals.iter().map(|s| raw_of(s))),
            m.transmitter.clone().unwrap_or_default(),
            receivers(m),
            comment,
        );
    }
    let _ = writeln!(
        out,
        "\n/// Every message of the DBC, in file order.\npub static MESSAGES: &[MessageDef] = &[\n{messages}];\n\n/// Each 11-bit ID's index in `MESSAGES` (255: none): a frame's message without a search.\npub static INDEX_BY_ID: [u8; 2048] = {index:?};"
    );
}

/// Per family (`CarBrakeStatus_05` → `car_brake_status`): its IDs, cycle, each signal's index
/// in the DBC order, LSB and range, and its value tables as enums, so that code names IDs,
/// signals and codes the compiler checks against the DBC.
fn family_modules(out: &mut String, dbc: &Dbc) {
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

fn main() {
    println!("cargo:rerun-if-changed={DBC}");
    let text = std::fs::read_to_string(DBC).unwrap_or_else(|e| fail(format!("cannot read: {e}")));
    let dbc =
        Dbc::try_from(text.as_str()).unwrap_or_else(|e| fail(format!("does not parse: {e:?}")));
    let mut out =
        String::from("// @generated by build.rs from dbc/emu_brake.dbc. Do not edit.\n\n");
    message_table(&mut out, &dbc);
    family_modules(&mut out, &dbc);
    let _ = writeln!(
        out,
        "\n/// The DBC's text, for tools that show or check it.\npub const DBC_TEXT: &str = include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/{DBC}\"));"
    );
    let dest = std::path::Path::new(
        &std::env::var("OUT_DIR").unwrap_or_else(|_| fail("no OUT_DIR".into())),
    )
    .join("wire.rs");
    std::fs::write(&dest, out)
        .unwrap_or_else(|e| fail(format!("cannot write {}: {e}", dest.display())));
}
