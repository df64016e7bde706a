//! `emu-brake dbc --check`: the rules the node relies on, checked on the DBC's tables.

use super::{MESSAGES, MessageDef};

/// Every problem found, one line each; empty when the DBC is sound.
pub fn check(messages: &[MessageDef]) -> Vec<String> {
    let mut problems = Vec::new();
    for (i, m) in messages.iter().enumerate() {
        if messages.iter().skip(i + 1).any(|o| o.id == m.id) {
            problems.push(format!("{} (0x{:03X}): ID is not unique", m.name, m.id));
        }
        sending(m, &mut problems);
        if m.dlc > 8 && !(m.fd && super::frame::fd_length(usize::from(m.dlc))) {
            problems.push(format!(
                "{}: {} bytes is neither classic CAN nor a CAN FD length",
                m.name, m.dlc
            ));
        }
        if m.fd != m.secoc.is_some() {
            problems.push(format!("{}: an FD frame is an authenticated one", m.name));
        }
        // The signals live in the data bytes, before any SecOC trailer.
        let bits = m.data_len() as u32 * 8;
        let mut used = 0u64;
        for s in m.signals {
            if s.len == 0 || s.start + s.len > bits {
                problems.push(format!(
                    "{}.{}: bits {}..{} do not fit {} bytes",
                    m.name,
                    s.name,
                    s.start,
                    s.start + s.len,
                    m.dlc
                ));
                continue;
            }
            let mask = (if s.len >= 64 {
                u64::MAX
            } else {
                (1u64 << s.len) - 1
            }) << s.start;
            if used & mask != 0 {
                problems.push(format!("{}.{}: overlaps another signal", m.name, s.name));
            }
            used |= mask;
            let (lo, hi) = if s.signed {
                (
                    -(2f64.powi(s.len as i32 - 1)),
                    2f64.powi(s.len as i32 - 1) - 1.0,
                )
            } else {
                (0.0, 2f64.powi(s.len as i32) - 1.0)
            };
            let (rmin, rmax) = ((s.min - s.offset) / s.factor, (s.max - s.offset) / s.factor);
            if rmin.min(rmax) < lo - 1e-6 || rmin.max(rmax) > hi + 1e-6 {
                problems.push(format!(
                    "{}.{}: [{}, {}] does not fit {} bits",
                    m.name, s.name, s.min, s.max, s.len
                ));
            }
        }
        if m.e2e_data_id.is_some() {
            let crc = m.signal("E2E_CRC");
            let ctr = m.signal("E2E_Counter");
            if !crc.is_some_and(|s| s.start == 0 && s.len == 8) {
                problems.push(format!("{}: E2E-protected but no E2E_CRC at 0|8", m.name));
            }
            if !ctr.is_some_and(|s| s.start == 8 && s.len == 4) {
                problems.push(format!(
                    "{}: E2E-protected but no E2E_Counter at 8|4",
                    m.name
                ));
            }
        }
        if m.comment.is_empty() {
            problems.push(format!("{}: no CM_ comment", m.name));
        }
    }
    problems
}

/// Who sends a message, and when.
fn sending(m: &MessageDef, problems: &mut Vec<String>) {
    if (m.cycle_ms == 0) != m.event {
        problems.push(format!(
            "{}: a cyclic message has a GenMsgCycleTime, an event one none",
            m.name
        ));
    }
    if m.transmitter.is_empty() || m.transmitter == "Vector__XXX" {
        problems.push(format!("{}: no transmitter", m.name));
    }
}

/// The compiled-in DBC's problems.
pub fn check_builtin() -> Vec<String> {
    check(MESSAGES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_dbc_is_sound() {
        assert_eq!(check_builtin(), Vec::<String>::new());
    }

    #[test]
    fn a_broken_table_is_caught() {
        let by = |n| *MessageDef::by_name(n).unwrap();
        let mut ms = vec![
            by("BrakeCommand"),
            by("VehicleMotion"),
            by("DriverCommand"),
            by("NMT"),
        ];
        ms[1].id = ms[0].id;
        ms[2].cycle_ms = 0;
        ms[2].e2e_data_id = Some(1);
        ms[2].signals = &[];
        ms[3].cycle_ms = 10;
        let p = check(&ms);
        assert!(p.iter().any(|l| l.contains("not unique")), "{p:?}");
        let cycle = "a cyclic message has a GenMsgCycleTime, an event one none";
        assert!(
            p.iter()
                .any(|l| l.starts_with("DriverCommand:") && l.contains(cycle)),
            "{p:?}"
        );
        assert!(
            p.iter().any(|l| l.starts_with("NMT:") && l.contains(cycle)),
            "{p:?}"
        );
        assert!(p.iter().any(|l| l.contains("no E2E_CRC")), "{p:?}");
    }
}
