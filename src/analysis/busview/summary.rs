//! `monitor --once`: the capture in a few lines, for CI logs and tests.

use super::{BusView, Presence};
use std::fmt::Write as _;

impl BusView {
    pub fn summary(&mut self) -> String {
        let mut s = String::new();
        let consist = self.consist().unwrap_or_else(|| "none seen".into());
        let cars = self.cars.iter().flatten().count();
        let units = consist.split('+').count();
        let _ = writeln!(
            s,
            "train: {consist} ({cars} cars in {units} units), from {} frames over {:.3} s",
            self.frames, self.now
        );
        match self.standstill_at {
            Some((t, x)) => {
                let from = self.applied_at.unwrap_or(0.0);
                let _ = writeln!(
                    s,
                    "stop: standstill at {x:.1} m, {:.2} s after the application at {from:.3} s; final speed {:.2} km/h",
                    t - from,
                    self.motion.speed_kmh
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "stop: no standstill; at the end {:.2} km/h at {:.1} m",
                    self.motion.speed_kmh, self.motion.distance_m
                );
            }
        }
        let c = self.command.clone();
        let eb = match self.eb_reason() {
            Some(why) => format!("latched ({why})"),
            None => "not latched".into(),
        };
        let _ = writeln!(
            s,
            "command: handle {}, level {}, mode {}, EB {eb}",
            c.handle.unwrap_or("-"),
            c.level.unwrap_or("-"),
            c.mode.unwrap_or("-")
        );
        for (i, car) in self.cars.iter().enumerate() {
            let Some(car) = car else { continue };
            let _ = writeln!(
                s,
                "car {} ({}, unit {}): FEB {:.1} kN, FAB {:.1} kN, pBC {:.0} kPa{}",
                i + 1,
                if car.motor { "M" } else { "T" },
                car.unit,
                car.feb_kn,
                car.fab_kn,
                car.pbc_kpa,
                car.tcu_state
                    .map_or(String::new(), |st| format!(", TCU {st}"))
            );
        }
        self.node_lines(&mut s);
        let mut e2e = String::new();
        for (fam, k) in &self.e2e {
            let _ = write!(
                e2e,
                " {fam} ok {} rep {} seq {} crc {};",
                k.ok, k.repeated, k.out_of_sequence, k.crc_or_data_id
            );
        }
        let _ = writeln!(s, "e2e:{}", e2e.trim_end_matches(';'));
        let _ = writeln!(
            s,
            "wire: {} frames, {} not in the DBC, {} error frames, {} bus-off",
            self.frames, self.unknown, self.error_frames, self.bus_off
        );
        for m in &self.marks {
            let _ = writeln!(s, "event at {:.3} s: {}", m.t_s, m.what);
        }
        s
    }

    fn node_lines(&mut self, s: &mut String) {
        for id in self.expected_nodes() {
            let nmt = self
                .nmt
                .get(&id)
                .map_or(String::new(), |s| format!(", NMT {s}"));
            let line = match self.presence(id) {
                Presence::NeverSeen => {
                    format!("node {}: MISSING (never heard){nmt}", Self::node_label(id))
                }
                p => {
                    let n = self.nodes.get(&id).cloned();
                    let n = n.as_ref();
                    let name = n.map_or_else(|| Self::node_label(id), |n| n.name.clone());
                    let state = n.and_then(|n| n.state).unwrap_or("heard");
                    let bits = n.map_or(0, |n| n.fault_bits);

                    match p {
                        Presence::Missing { since_s } => {
                            format!(
                                "node {name}: MISSING since {since_s:.3} s (last state {state}){nmt}"
                            )
                        }
                        _ => format!("node {name}: {state}, fault bits 0x{bits:04X}{nmt}"),
                    }
                }
            };
            let _ = writeln!(s, "{line}");
        }
    }
}
