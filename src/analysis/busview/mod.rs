//! The train as the bus shows it, from the frames alone (no parameter file): the cars and units
//! (from CarBrakeStatus' `Unit` and which cars send ElectricBrakeFeedback), the motion, the
//! command, every node's heartbeat, and the wire's health. What `monitor` draws, `monitor
//! --once` summarises and `plot CAPTURE` plots.
//!
//! **The view believes only frames that pass their E2E check** (CRC, counter, Data ID: E2E's
//! classifier): a frame that fails is counted, never shown as the train's state. It holds no
//! keys, so it checks no MAC: a frame forged with a good CRC and counter is shown here, never in
//! the node's own report, which `node::monitor` builds through `Watched`.

mod nodes;
mod summary;

pub use nodes::{NodeView, Presence};

use crate::model::curves::{BrakeCurves, BrakeLevel};
use crate::wire::frame::{self, Frame};
use crate::wire::{MessageDef, busload, e2e, sig};
use std::collections::{BTreeMap, VecDeque};

/// SocketCAN's error-frame flag and its bus-off class, as candump logs them.
use crate::wire::candump::CAN_ERR_FLAG;
const CAN_ERR_BUSOFF: u32 = 0x40;
/// How long the speed sparkline and the frame-rate window look back, s.
const HISTORY_S: f64 = 60.0;
const RATE_S: f64 = 1.0;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct CarView {
    pub unit: usize,
    /// Seen sending ElectricBrakeFeedback (its TCU): a motor car.
    pub motor: bool,
    pub feb_kn: f64,
    pub fab_kn: f64,
    pub pbc_kpa: f64,
    /// The TCU's feedback state (OK, DERATED, FAULT, OFF), for a motor car.
    pub tcu_state: Option<&'static str>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionSeen {
    pub speed_kmh: f64,
    pub distance_m: f64,
    pub decel_mps2: f64,
    pub standstill: bool,
    pub seen: bool,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommandSeen {
    pub handle: Option<&'static str>,
    pub loop_closed: bool,
    pub level: Option<&'static str>,
    pub level_code: f64,
    pub eb_latched: bool,
    pub mode: Option<&'static str>,
    /// When EB was first latched, s.
    pub eb_since: Option<f64>,
}

/// Something worth marking on a plot: the application, EB, a fault, a lost node.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub t_s: f64,
    pub what: String,
}

#[derive(Debug, Clone, Default)]
pub struct BusView {
    t0: Option<f64>,
    /// Seconds since the first frame.
    pub now: f64,
    pub cars: Vec<Option<CarView>>,
    pub nodes: BTreeMap<u32, NodeView>,
    /// Each node's NMT state as its last heartbeat gave it, by the node's key in `nodes`.
    pub nmt: BTreeMap<u32, &'static str>,
    pub motion: MotionSeen,
    pub command: CommandSeen,
    pub speed_history: VecDeque<(f64, f64)>,
    pub e2e: BTreeMap<&'static str, e2e::Counts>,
    receivers: BTreeMap<u32, e2e::Receiver>,
    pub frames: u64,
    pub unknown: u64,
    pub error_frames: u64,
    pub bus_off: u64,
    window: VecDeque<(f64, u32)>,
    swept_at: f64,
    pub marks: Vec<Mark>,
    pub applied_at: Option<f64>,
    pub standstill_at: Option<(f64, f64)>,
    /// `simulate --csv` rows from the application on, one a VehicleMotion frame.
    pub rows: Vec<Vec<f64>>,
    curves: Option<BrakeCurves>,
    /// The train the CCU last wrote into the vehicle (`train`), and the directory being written.
    train: Option<String>,
    directory: [u32; 16],
}

/// Signal `i` of a message, by its value-table name.
fn named(msg: &MessageDef, v: &[f64; 8], i: usize) -> Option<&'static str> {
    msg.signals.get(i)?.value_name(*v.get(i)?)
}

impl BusView {
    /// `curves` give the commanded deceleration of a plot's rows (the parameters' own, or the
    /// paper's); the view needs nothing else.
    pub fn new(curves: Option<BrakeCurves>) -> Self {
        Self {
            curves,
            ..Self::default()
        }
    }

    /// Clears the counters (the `c` key): E2E classes, error frames, rates.
    pub fn clear_counters(&mut self) {
        self.e2e.clear();
        self.error_frames = 0;
        self.bus_off = 0;
        self.unknown = 0;
        self.frames = 0;
        self.window.clear();
    }

    /// One frame at `t_s` (any clock: times count from the first frame).
    pub fn on_frame(&mut self, t_s: f64, id: u32, extended: bool, data: &[u8]) {
        let t0 = *self.t0.get_or_insert(t_s);
        let t = (t_s - t0).max(self.now);
        self.now = t;
        if t - self.swept_at >= 0.1 {
            // Missing nodes are marked when they go missing, not when someone looks.
            self.swept_at = t;
            let ids: Vec<u32> = self.nodes.keys().copied().collect();
            for id in ids {
                self.presence(id);
            }
        }
        if extended && id & CAN_ERR_FLAG != 0 {
            self.on_error_frame(id);
            return;
        }
        self.frames += 1;
        self.window.push_back((t, bits_of(data.len())));
        while self.window.front().is_some_and(|(w, _)| *w < t - RATE_S) {
            self.window.pop_front();
        }
        if !extended && self.on_vehicle_sdo(t, id, data) {
            return;
        }
        let msg = (!extended).then(|| MessageDef::by_id(id)).flatten();
        let f = |m: &MessageDef| {
            if m.fd {
                Frame::fd(id, data)
            } else {
                Frame::from_parts(id, data)
            }
        };
        let (Some(msg), Some(f)) = (msg, msg.and_then(f)) else {
            self.unknown += 1;
            return;
        };
        if !self.accept(msg, &f) {
            return;
        }
        let Some(v) = frame::values(msg, &f) else {
            return;
        };
        self.apply(t, msg, &v);
    }

    /// Error counts from a live port's statistics (a socket reports them apart from frames).
    pub fn on_errors(&mut self, error_frames: u64, bus_off: u64) {
        self.error_frames = self.error_frames.max(error_frames);
        self.bus_off = self.bus_off.max(bus_off);
    }

    fn on_error_frame(&mut self, id: u32) {
        self.error_frames += 1;
        if id & CAN_ERR_BUSOFF != 0 {
            self.bus_off += 1;
            let t = self.now;
            self.mark(t, "bus-off".into());
        }
    }

    fn accept(&mut self, msg: &'static MessageDef, f: &Frame) -> bool {
        let Some(data_id) = msg.e2e_data_id else {
            return true;
        };
        let r = self
            .receivers
            .entry(msg.id)
            .or_insert_with(|| e2e::Receiver::classifier(data_id));
        let c = r.on_frame(msg.data_of(f.payload()));
        self.e2e.entry(msg.family()).or_default().add(c.class);
        c.accept
    }

    fn mark(&mut self, t_s: f64, what: String) {
        self.marks.push(Mark { t_s, what });
    }

    fn apply(&mut self, t: f64, msg: &'static MessageDef, v: &[f64; 8]) {
        let index = |base: u32| (msg.id - base) as usize;
        match msg.family() {
            "DriverCommand" | "DriverCommandAuth" => {
                use sig::driver_command as dc;
                self.command.handle = named(msg, v, dc::BRAKE_HANDLE);
                self.command.loop_closed = v[dc::EMERGENCY_LOOP] >= 1.0;
                // One desk, whichever of its frames it sends (the rig's or the node's own).
                self.seen_node(t, dc::FIRST_ID, None, 0);
            }
            "BrakeCommand" => self.on_command(t, msg, v),
            "CarBrakeStatus" => {
                use sig::car_brake_status as cb;
                let car = self.car(index(cb::FIRST_ID));
                car.feb_kn = v[cb::ELECTRIC_FORCE];
                car.fab_kn = v[cb::PNEUMATIC_FORCE];
                car.pbc_kpa = v[cb::CYLINDER_PRESSURE];
                car.unit = v[cb::UNIT] as usize;
            }
            "ElectricBrakeFeedback" => {
                use sig::electric_brake_feedback as fb;
                let state = named(msg, v, fb::STATE);
                let car = self.car(index(fb::FIRST_ID));
                car.motor = true;
                car.tcu_state = state;
            }
            "VehicleMotion" => self.on_motion(t, v),
            "NodeStatus" => {
                use sig::node_status as ns;
                let state = named(msg, v, ns::STATE);
                self.seen_node(t, msg.id, state, v[ns::FAULT_BITS] as u16);
            }
            "Heartbeat" => {
                let nmt = named(msg, v, sig::heartbeat::NMT_STATE);
                self.seen_heartbeat(msg.id, nmt);
            }
            _ => {}
        }
    }

    fn car(&mut self, i: usize) -> &mut CarView {
        if self.cars.len() <= i {
            self.cars.resize(i + 1, None);
        }
        self.cars[i].get_or_insert_with(CarView::default)
    }

    fn on_command(&mut self, t: f64, msg: &'static MessageDef, v: &[f64; 8]) {
        use sig::brake_command as bc;
        let c = &mut self.command;
        c.level = named(msg, v, bc::LEVEL);
        c.level_code = v[bc::LEVEL];
        c.mode = named(msg, v, bc::MODE);
        let latched = v[bc::EB_LATCHED] >= 1.0;
        let newly = latched && !c.eb_latched;
        c.eb_latched = latched;
        if newly && c.eb_since.is_none() {
            c.eb_since = Some(t);
            let why = self.eb_why();
            self.mark(t, format!("EB latched ({why})"));
        }
        if self.applied_at.is_none() && v[bc::LEVEL] > 0.0 {
            self.applied_at = Some(t);
            let level = self.command.level.unwrap_or("?");
            self.mark(t, format!("applied {level}"));
        }
    }

    fn on_motion(&mut self, t: f64, v: &[f64; 8]) {
        use sig::vehicle_motion as vm;
        let m = &mut self.motion;
        m.speed_kmh = v[vm::SPEED];
        m.distance_m = v[vm::DISTANCE];
        m.decel_mps2 = v[vm::DECELERATION];
        m.standstill = v[vm::STANDSTILL] >= 1.0;
        m.seen = true;
        self.speed_history.push_back((t, m.speed_kmh));
        while self
            .speed_history
            .front()
            .is_some_and(|(h, _)| *h < t - HISTORY_S)
        {
            self.speed_history.pop_front();
        }
        if let Some(t0) = self.applied_at
            && self.standstill_at.is_none()
            && t > t0
        {
            self.push_row(t - t0);
            if self.motion.standstill {
                self.standstill_at = Some((t, self.motion.distance_m));
                let x = self.motion.distance_m;
                self.mark(t, format!("standstill at {x:.1} m"));
            }
        }
    }

    fn push_row(&mut self, t: f64) {
        let m = &self.motion;
        let level = frame::level_from_code(self.command.level_code);
        let a_ref = self
            .curves
            .as_ref()
            .filter(|_| level != BrakeLevel::Release)
            .map_or(0.0, |c| c.target(level, m.speed_kmh));
        let cars = self.cars.iter().map(|c| {
            let c = c.clone().unwrap_or_default();
            [c.feb_kn, c.fab_kn, c.pbc_kpa]
        });
        let mut row = Vec::new();
        crate::model::trace::write_row(
            &mut row,
            [
                t,
                m.speed_kmh,
                m.distance_m,
                a_ref,
                m.decel_mps2,
                m.decel_mps2,
            ],
            cars,
        );
        self.rows.push(row);
    }

    /// Frames a second over the last second, and the bus load they make at `bitrate`, %.
    pub fn rate(&self, bitrate: u32) -> (f64, f64) {
        let span = match (self.window.front(), self.window.back()) {
            (Some(a), Some(b)) if b.0 > a.0 => (b.0 - a.0).max(RATE_S / 10.0),
            _ => return (0.0, 0.0),
        };
        let bits: u64 = self.window.iter().map(|(_, b)| u64::from(*b)).sum();
        let n = self.window.len() as f64;
        (
            n / span,
            100.0 * bits as f64 / span / f64::from(bitrate.max(1)),
        )
    }

    /// The consist as found: the train the CCU formed, or `TM+MMT` from the CarBrakeStatus
    /// frames, or `None` before any.
    pub fn consist(&self) -> Option<String> {
        if let Some(t) = &self.train {
            return Some(t.clone());
        }
        let mut units: BTreeMap<usize, String> = BTreeMap::new();
        for c in self.cars.iter().flatten() {
            units
                .entry(c.unit)
                .or_default()
                .push(if c.motor { 'M' } else { 'T' });
        }
        (!units.is_empty()).then(|| units.into_values().collect::<Vec<_>>().join("+"))
    }
}

mod train;

#[cfg(test)]
mod tests;

/// A frame's worst-case bit times: an FD one's data phase at 4 × the nominal rate, as
/// `busload` assumes by default.
fn bits_of(len: usize) -> u32 {
    match u8::try_from(len) {
        Ok(n) if n <= 8 => busload::worst_case_bits(n),
        Ok(n) => busload::fd_bits(n, 4.0).ceil() as u32,
        Err(_) => busload::fd_bits(64, 4.0).ceil() as u32,
    }
}
