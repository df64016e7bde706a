//! A node's EDS (CiA 306, an INI file), written from the same table the SDO server answers
//! from (`od::ENTRIES`) and with the node's values as the defaults, so that a CANopen tool's
//! view of a node is the node's own.

use super::live::{Live, type_of};
use super::od::{Common, DataType, Entry, product_code};
use super::pdo::{self, Pdos};
use super::sdo::Dictionary;
use std::fmt::Write;

/// The objects CiA 301 makes mandatory; the rest of the table is optional.
const MANDATORY: [u16; 3] = [0x1000, 0x1001, 0x1018];

fn indices(entries: &[Entry]) -> Vec<u16> {
    let mut v: Vec<u16> = entries.iter().map(|e| e.index).collect();
    v.dedup();
    v
}

/// The default an entry has on this node, as an EDS writes it.
fn default_of(od: &Common, e: &Entry) -> String {
    let v = od.read(e.index, e.sub).ok();
    let bytes = v.as_ref().map_or(&[][..], |v| v.as_slice());
    match e.ty {
        DataType::VisibleString => String::from_utf8_lossy(bytes).into_owned(),
        _ => {
            let mut n = [0u8; 4];
            for (d, b) in n.iter_mut().zip(bytes) {
                *d = *b;
            }
            format!("0x{:X}", u32::from_le_bytes(n))
        }
    }
}

fn var(out: &mut String, section: &str, name: &str, ty: DataType, access: &str, default: &str) {
    mappable(out, section, name, ty, access, default, false);
}

fn mappable(
    out: &mut String,
    section: &str,
    name: &str,
    ty: DataType,
    access: &str,
    default: &str,
    pdo: bool,
) {
    let _ = writeln!(out, "\n[{section}]\nParameterName={name}\nObjectType=0x7");
    let _ = writeln!(out, "DataType=0x{:04X}\nAccessType={access}", ty.code());
    let _ = writeln!(out, "DefaultValue={default}\nPDOMapping={}", u8::from(pdo));
}

/// A record's header and its sub-index 0 (the highest sub-index).
fn record(out: &mut String, index: u16, name: &str, highest: u8, subs: usize) {
    let _ = writeln!(
        out,
        "\n[{index:04X}]\nParameterName={name}\nObjectType=0x9\nSubNumber={}",
        subs + 1
    );
    highest_sub(out, index, highest);
}

/// Sub-index 0 of a record or array: its highest sub-index.
fn highest_sub(out: &mut String, index: u16, highest: u8) {
    let section = format!("{index:04X}sub0");
    let h = highest.to_string();
    let name = "Highest sub-index supported";
    var(out, &section, name, DataType::Unsigned8, "const", &h);
}

/// An entry of the table as a variable of its own section.
fn entry(out: &mut String, section: &str, od: &Common, e: &Entry) {
    let default = default_of(od, e);
    var(out, section, e.name, e.ty, e.access.eds(), &default);
}

fn object(out: &mut String, od: &Common, entries: &[Entry], index: u16) {
    let subs: Vec<&Entry> = entries.iter().filter(|e| e.index == index).collect();
    if let [only] = subs[..]
        && only.sub == 0
    {
        return entry(out, &format!("{index:04X}"), od, only);
    }
    let (kind, name) = match index {
        0x1003 => ("0x8", "Pre-defined error field"),
        0x1018 => ("0x9", "Identity object"),
        0x3000 => ("0x9", "Node parameters"),
        0x2200 => ("0x9", "Unit self-description"),
        0x2210 => ("0x8", "Train directory"),
        0x2211 => ("0x8", "Train car masses"),
        _ => ("0x9", "Record"),
    };
    let highest = subs.iter().map(|e| e.sub).max().unwrap_or(0);
    let _ = writeln!(
        out,
        "\n[{index:04X}]\nParameterName={name}\nObjectType={kind}"
    );
    let _ = writeln!(out, "SubNumber={}", highest + 1);
    if subs.iter().all(|e| e.sub != 0) {
        highest_sub(out, index, highest);
    }
    for e in subs {
        entry(out, &format!("{index:04X}sub{:X}", e.sub), od, e);
    }
}

/// The live objects (`live`): a record each, a signal of the PDO a sub-index, read-only and
/// mappable.
fn live_objects(out: &mut String, live: &Live) {
    for (index, msg) in live.objects() {
        let n = msg.signals.len();
        let how = if index >= super::live::HEARD {
            "taken"
        } else {
            "sent"
        };
        let name = format!("{}, as last {how}", msg.name);
        record(out, index, &name, n as u8, n);
        for (s, sig) in msg.signals.iter().enumerate() {
            // The raw value; the DBC's scaling, given in the name, makes it physical.
            let name = format!(
                "{} (raw: x {} + {} {})",
                sig.name, sig.factor, sig.offset, sig.unit
            );
            let section = format!("{index:04X}sub{:X}", s + 1);
            mappable(
                out,
                &section,
                name.trim_end(),
                type_of(sig),
                "ro",
                "0",
                true,
            );
        }
    }
}

/// The PDOs' communication and mapping objects (`pdo`), read-only, with the node's values.
fn pdo_objects(out: &mut String, pdos: &Pdos) {
    use DataType::{Unsigned8 as U8, Unsigned16 as U16, Unsigned32 as U32};
    let lists = [
        (
            pdos.rx(),
            pdo::RX_COMM,
            pdo::RX_MAP,
            "RPDO",
            super::live::HEARD,
        ),
        (
            pdos.tx(),
            pdo::TX_COMM,
            pdo::TX_MAP,
            "TPDO",
            super::live::SENT,
        ),
    ];
    for (list, comm, map, what, live) in lists {
        for (i, c) in (0u16..).zip(list) {
            let tpdo = what == "TPDO";
            let mut subs = vec![
                (
                    1,
                    "COB-ID used by PDO",
                    U32,
                    format!("0x{:X}", c.msg.id | 1 << 30),
                ),
                (2, "Transmission type", U8, c.trans.to_string()),
                (3, "Inhibit time", U16, "0".into()),
                (5, "Event timer", U16, c.timer_ms.to_string()),
            ];
            if tpdo {
                subs.push((6, "SYNC start value", U8, c.start.to_string()));
            }
            let name = format!("{what} {} communication parameter ({})", i + 1, c.msg.name);
            let highest = subs.last().map_or(0, |s| s.0);
            record(out, comm + i, &name, highest, subs.len());
            for (sub, n, ty, v) in subs {
                var(out, &format!("{:04X}sub{sub:X}", comm + i), n, ty, "ro", &v);
            }
            let mut entries = Vec::new();
            pdo::entries(c.msg, live + i, &mut |e| entries.push(e));
            let name = format!("{what} {} mapping parameter ({})", i + 1, c.msg.name);
            record(out, map + i, &name, entries.len() as u8, entries.len());
            for (k, e) in entries.iter().enumerate() {
                let section = format!("{:04X}sub{:X}", map + i, k + 1);
                let n = format!("PDO mapping entry {}", k + 1);
                var(out, &section, &n, U32, "ro", &format!("0x{e:08X}"));
            }
        }
    }
}

/// The EDS of the node `od` describes, with its live values `live` and PDO objects `pdos`.
pub fn eds(od: &Common, live: &Live, pdos: &Pdos) -> String {
    let mut out = String::new();
    let product = od.name.as_slice();
    let product = String::from_utf8_lossy(product);
    let _ = writeln!(
        out,
        "[FileInfo]\nFileName={}.eds\nFileVersion=1\nFileRevision=0",
        od.role
    );
    let _ = writeln!(
        out,
        "EDSVersion=4.0\nDescription={product}, node-ID {}",
        od.node
    );
    let _ = writeln!(out, "CreatedBy=emu-brake");
    let _ = writeln!(
        out,
        "\n[DeviceInfo]\nVendorName=emu-brake\nVendorNumber=0x0"
    );
    let _ = writeln!(
        out,
        "ProductName={product}\nProductNumber=0x{:X}",
        product_code(od.role)
    );
    let _ = writeln!(out, "RevisionNumber=0x{:X}\nBaudRate_1000=1", od.revision);
    let _ = writeln!(
        out,
        "SimpleBootUpSlave=1\nSimpleBootUpMaster=0\nGranularity=1"
    );
    let (rx, tx) = (pdos.rx().len(), pdos.tx().len());
    let _ = writeln!(out, "NrOfRxPDO={rx}\nNrOfTxPDO={tx}\nLSS_Supported=0");
    // The dummy types the mappings fill gaps with (`pdo::entries`).
    let _ = writeln!(out, "\n[DummyUsage]");
    for d in 1..=7 {
        let _ = writeln!(out, "Dummy{d:04}={}", u8::from(matches!(d, 1 | 5 | 6 | 7)));
    }
    let entries = od.entries();
    let common = indices(&entries);
    let mut all = common.clone();
    let pdo_index = |list: &[pdo::Comm], base: u16| (base..).take(list.len());
    all.extend(pdo_index(pdos.rx(), pdo::RX_COMM));
    all.extend(pdo_index(pdos.rx(), pdo::RX_MAP));
    all.extend(pdo_index(pdos.tx(), pdo::TX_COMM));
    all.extend(pdo_index(pdos.tx(), pdo::TX_MAP));
    all.extend(live.objects().map(|(i, _)| i));
    all.sort_unstable();
    // CiA 306: the mandatory three, the rest of the communication profile (below 0x2000),
    // and the manufacturer's segment (0x2000-0x5FFF).
    let mandatory: Vec<u16> = all
        .iter()
        .copied()
        .filter(|i| MANDATORY.contains(i))
        .collect();
    let optional: Vec<u16> = (all.iter().copied())
        .filter(|i| !MANDATORY.contains(i) && *i < 0x2000)
        .collect();
    let manufacturer: Vec<u16> = all.iter().copied().filter(|i| *i >= 0x2000).collect();
    for (section, list) in [
        ("MandatoryObjects", &mandatory),
        ("OptionalObjects", &optional),
        ("ManufacturerObjects", &manufacturer),
    ] {
        let _ = writeln!(out, "\n[{section}]\nSupportedObjects={}", list.len());
        for (n, i) in list.iter().enumerate() {
            let _ = writeln!(out, "{}=0x{i:04X}", n + 1);
        }
    }
    for i in common {
        object(&mut out, od, &entries, i);
    }
    pdo_objects(&mut out, pdos);
    live_objects(&mut out, live);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::RoleId;
    use crate::node::canopen::emcy::Errors;
    use crate::node::canopen::sdo::Value;

    #[test]
    fn the_eds_lists_every_object_of_the_table_with_the_nodes_values() {
        let od = Common {
            role: RoleId::Ebcu(2),
            node: 17,
            name: Value::of(b"emu-brake EBCU02").unwrap(),
            errors: Errors::default(),
            heartbeat_ms: 100,
            revision: 0x0001_0000,
            params: Default::default(),
            retimed: false,
            own: Default::default(),
        };
        let ubc = crate::wire::MessageDef::by_id(crate::wire::sig::unit_brake_command::IDS[1]);
        let live = Live::of(ubc.into_iter().collect(), Vec::new());
        let pdos = Pdos::default().with_tx(live.sent_objects().map(|(_, m)| m), 10_000, false);
        let text = eds(&od, &live, &pdos);
        let section = |s: &str| text.contains(&format!("\n[{s}]\n"));
        for e in super::super::od::ENTRIES {
            let s =
                if e.index == 0x1000 || e.index == 0x1001 || e.index == 0x1008 || e.index == 0x1017
                {
                    format!("{:04X}", e.index)
                } else {
                    format!("{:04X}sub{:X}", e.index, e.sub)
                };
            assert!(section(&s), "[{s}] missing");
        }
        assert!(section("1018sub0") && section("1018") && section("1003"));
        assert!(
            text.contains("[MandatoryObjects]\nSupportedObjects=3\n1=0x1000\n2=0x1001\n3=0x1018\n"),
            "{text}"
        );
        assert!(text.contains("ParameterName=Serial number\nObjectType=0x7\nDataType=0x0007\nAccessType=ro\nDefaultValue=0x11\n"), "{text}");
        assert!(text.contains("DefaultValue=emu-brake EBCU02\n"));
        assert!(text.contains("ProductNumber=0x4\n"));
        assert!(text.contains("[ManufacturerObjects]\nSupportedObjects=2\n1=0x2000\n2=0x3000\n"));
        assert!(section("2000") && section("2000sub0") && section("2000sub3"));
        assert!(section("1800sub1") && section("1A00sub1") && !section("1400"));
        assert!(text.contains("NrOfRxPDO=0\nNrOfTxPDO=1\n"));
        assert!(
            text.contains("\n[OptionalObjects]\nSupportedObjects=5\n"),
            "{text}"
        );
        assert!(
            text.contains("ParameterName=ElectricRequest (raw: x 0.1 + 0 kN)\n"),
            "{text}"
        );
    }
}
