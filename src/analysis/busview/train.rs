//! The train a CCU formed on the bus (`run --consist auto`), as the frames show it: its SDO
//! downloads of the train directory into the vehicle (0x2210, `node::canopen::own`). A
//! directory committed (0x2210:0) is the consist in force, and a mark on the timeline.

use super::BusView;
use crate::node::canopen::{cob, own};
use crate::node::formation;

/// The vehicle's node-ID (`node::canopen::node_id`).
const VEHICLE: u8 = 2;

impl BusView {
    /// A frame on the vehicle's SDO request channel; whether it was one.
    pub(super) fn on_vehicle_sdo(&mut self, t: f64, id: u32, data: &[u8]) -> bool {
        if id != cob::sdo_rx(VEHICLE) {
            return false;
        }
        // An expedited initiate download (ccs 1, e = 1) of the train directory.
        let Ok([cs, lo, hi, sub, a, b, c, d]) = <[u8; 8]>::try_from(data) else {
            return true;
        };
        if cs & 0xE2 != 0x22 || u16::from_le_bytes([lo, hi]) != own::TRAIN {
            return true;
        }
        let v = u32::from_le_bytes([a, b, c, d]);
        match usize::from(sub) {
            0 => self.commit(t, usize::from(a)),
            s => {
                if let Some(slot) = self.directory.get_mut(s - 1) {
                    *slot = v;
                }
            }
        }
        true
    }

    fn commit(&mut self, t: f64, n: usize) {
        let units: Option<Vec<String>> = (self.directory.iter().take(n))
            .map(|v| formation::unpack(*v).ok())
            .map(|u| u.map(|(_, k)| k.iter().map(|c| c.letter()).collect()))
            .collect();
        let Some(units) = units.filter(|u| !u.is_empty()) else {
            return;
        };
        let consist = units.join("+");
        if self.train.as_deref() != Some(&consist) {
            self.mark(t, format!("train formed: {consist}"));
        }
        // The cars of a unit that left are no longer the train's.
        let slots: Vec<usize> = (self.directory.iter().take(n))
            .filter_map(|v| formation::unpack(*v).ok())
            .map(|(p, _)| p.slot)
            .collect();
        for c in self.cars.iter_mut() {
            if c.as_ref().is_some_and(|c| !slots.contains(&c.unit)) {
                *c = None;
            }
        }
        self.train = Some(consist);
    }
}
