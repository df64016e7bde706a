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

// The per-family modules (`sig::brake_command`): IDs, indices, LSBs, ranges, value enums.
#[path = "build/families.rs"]
mod families;
use families::{family_modules, value_table};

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
    let mut index = vec![u16::MAX; 2048];
    for (mi, m) in dbc.messages.iter().enumerate() {
        let MessageId::Standard(id) = m.id else {
            fail(format!("{}: only 11-bit IDs are used", m.name));
        };
        match (index.get_mut(usize::from(id)), u16::try_from(mi)) {
            (Some(slot), Ok(i)) if i < u16::MAX => *slot = i,
            _ => fail(format!(
                "{}: more than 65534 messages, or an ID past 0x7FF",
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
        let event = attr_int(dbc, m.id, "GenMsgSendType") == Some(1);
        let delay = attr_int(dbc, m.id, "GenMsgStartDelayTime").unwrap_or(0);
        let data_id = attr_int(dbc, m.id, "EmuE2EDataId")
            .map_or("None".to_string(), |d| format!("Some({d})"));
        let _ = writeln!(out, "const SIGNALS_{mi}: &[SignalDef] = &[\n{sigs}];");
        let _ = writeln!(
            messages,
            "    MessageDef {{ id: {id:#05x}, name: {:?}, dlc: {}, fd: {fd}, secoc: {secoc}, reserved: {:#018x}, ranged: {:#x}, transmitter: {:?}, receivers: &{:?}, cycle_ms: {cycle}, event: {event}, tick_multiple: {tick}, start_delay_ms: {delay}, e2e_data_id: {data_id}, comment: {:?}, signals: SIGNALS_{mi} }},",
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
        "\n/// Every message of the DBC, in file order.\npub static MESSAGES: &[MessageDef] = &[\n{messages}];\n\n/// Each 11-bit ID's index in `MESSAGES` (65535: none): a frame's message without a search.\npub static INDEX_BY_ID: [u16; 2048] = {index:?};"
    );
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
