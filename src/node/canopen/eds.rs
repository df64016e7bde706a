//! A node's EDS (CiA 306, an INI file), written from the same table the SDO server answers
//! from (`od::ENTRIES`) and with the node's values as the defaults, so that a CANopen tool's
//! view of a node is the node's own.

use super::live::Live;
use super::od::{Common, DataType, ENTRIES, Entry, product_code};
use super::sdo::Dictionary;
use std::fmt::Write;

/// The objects CiA 301 makes mandatory; the rest of the table is optional.
const MANDATORY: [u16; 3] = [0x1000, 0x1001, 0x1018];

fn indices() -> Vec<u16> {
    let mut v: Vec<u16> = ENTRIES.iter().map(|e| e.index).collect();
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
    let _ = writeln!(out, "\n[{section}]\nParameterName={name}\nObjectType=0x7");
    let _ = writeln!(out, "DataType=0x{:04X}\nAccessType={access}", ty.code());
    let _ = writeln!(out, "DefaultValue={default}\nPDOMapping=0");
}

/// An entry of the table as a variable of its own section.
fn entry(out: &mut String, section: &str, od: &Common, e: &Entry) {
    let default = default_of(od, e);
    var(out, section, e.name, e.ty, e.access.eds(), &default);
}

fn object(out: &mut String, od: &Common, index: u16) {
    let subs: Vec<&Entry> = ENTRIES.iter().filter(|e| e.index == index).collect();
    if let [only] = subs[..]
        && only.sub == 0
    {
        return entry(out, &format!("{index:04X}"), od, only);
    }
    let (kind, name) = match index {
        0x1003 => ("0x8", "Pre-defined error field"),
        0x1018 => ("0x9", "Identity object"),
        _ => ("0x9", "Record"),
    };
    let highest = subs.iter().map(|e| e.sub).max().unwrap_or(0);
    let _ = writeln!(
        out,
        "\n[{index:04X}]\nParameterName={name}\nObjectType={kind}"
    );
    let _ = writeln!(out, "SubNumber={}", highest + 1);
    if subs.iter().all(|e| e.sub != 0) {
        let section = format!("{index:04X}sub0");
        let n = highest.to_string();
        var(
            out,
            &section,
            "Highest sub-index supported",
            DataType::Unsigned8,
            "const",
            &n,
        );
    }
    for e in subs {
        entry(out, &format!("{index:04X}sub{:X}", e.sub), od, e);
    }
}

/// The live objects (`live`): a record each, a signal of the PDO a sub-index, read-only.
fn live_objects(out: &mut String, live: &Live) {
    for (index, msg) in live.objects() {
        let n = msg.signals.len();
        let _ = writeln!(
            out,
            "\n[{index:04X}]\nParameterName={}, as last sent\nObjectType=0x9\nSubNumber={}",
            msg.name,
            n + 1
        );
        let section = format!("{index:04X}sub0");
        let highest = n.to_string();
        var(
            out,
            &section,
            "Highest sub-index supported",
            DataType::Unsigned8,
            "const",
            &highest,
        );
        for (s, sig) in msg.signals.iter().enumerate() {
            // The raw value; the DBC's scaling, given in the name, makes it physical.
            let name = format!(
                "{} (raw: x {} + {} {})",
                sig.name, sig.factor, sig.offset, sig.unit
            );
            let section = format!("{index:04X}sub{:X}", s + 1);
            var(
                out,
                &section,
                name.trim_end(),
                DataType::Unsigned32,
                "ro",
                "0",
            );
        }
    }
}

/// The EDS of the node `od` describes, with its live values `live`.
pub fn eds(od: &Common, live: &Live) -> String {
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
        "SimpleBootUpSlave=1\nSimpleBootUpMaster=0\nGranularity=8"
    );
    let _ = writeln!(out, "NrOfRxPDO=0\nNrOfTxPDO=0\nLSS_Supported=0");
    let all = indices();
    let (mandatory, optional): (Vec<u16>, Vec<u16>) =
        all.iter().partition(|i| MANDATORY.contains(i));
    for (section, list) in [
        ("MandatoryObjects", &mandatory),
        ("OptionalObjects", &optional),
    ] {
        let _ = writeln!(out, "\n[{section}]\nSupportedObjects={}", list.len());
        for (n, i) in list.iter().enumerate() {
            let _ = writeln!(out, "{}=0x{i:04X}", n + 1);
        }
    }
    let objects: Vec<u16> = live.objects().map(|(i, _)| i).collect();
    let _ = writeln!(
        out,
        "\n[ManufacturerObjects]\nSupportedObjects={}",
        objects.len()
    );
    for (n, i) in objects.iter().enumerate() {
        let _ = writeln!(out, "{}=0x{i:04X}", n + 1);
    }
    for i in all {
        object(&mut out, od, i);
    }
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
        };
        let ubc = crate::wire::MessageDef::by_id(crate::wire::sig::unit_brake_command::IDS[1]);
        let text = eds(&od, &Live::of(ubc.into_iter().collect()));
        let section = |s: &str| text.contains(&format!("\n[{s}]\n"));
        for e in ENTRIES {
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
        assert!(text.contains("[ManufacturerObjects]\nSupportedObjects=1\n1=0x2000\n"));
        assert!(section("2000") && section("2000sub0") && section("2000sub3"));
        assert!(
            text.contains("ParameterName=ElectricRequest (raw: x 0.1 + 0 kN)\n"),
            "{text}"
        );
    }
}
