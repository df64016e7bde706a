//! Where the monitor's frames come from: a capture replayed at its own pace (or faster), or a
//! live SocketCAN interface read on a thread of its own.

use super::InputError;
use anyhow::Result;
use emu_brake::analysis::busview::BusView;
use emu_brake::shell::capture::{CaptureReader, LogFormat};
use emu_brake::wire::candump::LogFrame;
use emu_brake::wire::sig;
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

/// At most this many frames between two screens at `--speed 0`.
const BATCH: usize = 50_000;

pub struct Replay {
    reader: CaptureReader,
    pending: Option<LogFrame>,
    first_us: Option<u64>,
    /// The replay's position, µs since the capture's first frame.
    pos_us: f64,
    speed: f64,
    ended: bool,
}

pub enum Live {
    Frame(f64, emu_brake::wire::frame::Frame),
    Errors(u64, u64),
    Gone(String),
}

pub enum Source {
    Replay(Box<Replay>),
    Live {
        rx: mpsc::Receiver<Live>,
        gone: Option<String>,
    },
}

impl Replay {
    /// The next frame, if it is due by `until_us` (any frame when `None`).
    fn next_due(&mut self, until_us: Option<f64>) -> Result<Option<LogFrame>> {
        if self.pending.is_none() {
            match self.reader.next() {
                Some(f) => self.pending = Some(f.map_err(|e| InputError(e.to_string()))?),
                None => {
                    self.ended = true;
                    return Ok(None);
                }
            }
        }
        let Some(f) = &self.pending else {
            return Ok(None);
        };
        let t = f.time_us.unwrap_or(0);
        let first = *self.first_us.get_or_insert(t);
        if until_us.is_some_and(|u| t.saturating_sub(first) as f64 > u) {
            return Ok(None);
        }
        Ok(self.pending.take())
    }

    fn feed(view: &mut BusView, f: &LogFrame) {
        let t = f.time_us.unwrap_or(0) as f64 / 1e6;
        view.on_frame(t, f.id, f.extended, &f.data);
    }

    pub fn feed_all(&mut self, view: &mut BusView) -> Result<()> {
        while let Some(f) = self.next_due(None)? {
            Self::feed(view, &f);
        }
        Ok(())
    }
}

fn live(iface: &str) -> Result<mpsc::Receiver<Live>> {
    let (tx, rx) = mpsc::channel();
    let (ready_tx, ready_rx) = mpsc::channel();
    let iface = iface.to_string();
    std::thread::spawn(move || {
        let rt = match tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        {
            Ok(rt) => rt,
            Err(e) => {
                let _ = ready_tx.send(Err(e.to_string()));
                return;
            }
        };
        rt.block_on(async move {
            let mut port = match emu_brake::shell::bus::Port::socketcan(&iface, None) {
                Ok(p) => p,
                Err(e) => {
                    let _ = ready_tx.send(Err(format!("interface `{iface}`: {e}")));
                    return;
                }
            };
            let _ = ready_tx.send(Ok(()));
            let t0 = std::time::Instant::now();
            while let Some(s) = port.recv(|| t0.elapsed().as_secs_f64()).await {
                let f = s.frame;
                let stats = Live::Errors(port.stats.error_frames, port.stats.bus_off);
                if tx.send(Live::Frame(s.t_s, f)).is_err() || tx.send(stats).is_err() {
                    return;
                }
            }
            let _ = tx.send(Live::Gone(format!("interface `{iface}` closed")));
        });
    });
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(rx),
        Ok(Err(e)) => Err(InputError(e).into()),
        Err(_) => Err(anyhow::anyhow!("the live reader did not start")),
    }
}

impl Source {
    /// A capture when the input is a file or names one; an interface otherwise.
    pub fn open(input: &str, speed: f64) -> Result<Self> {
        let path = Path::new(input);
        if path.exists() || LogFormat::from_path(path).is_ok() {
            let reader = CaptureReader::open(path).map_err(|e| InputError(e.to_string()))?;
            return Ok(Source::Replay(Box::new(Replay {
                reader,
                pending: None,
                first_us: None,
                pos_us: 0.0,
                speed,
                ended: false,
            })));
        }
        Ok(Source::Live {
            rx: live(input)?,
            gone: None,
        })
    }

    pub fn ended(&self) -> bool {
        match self {
            Source::Replay(r) => r.ended,
            Source::Live { gone, .. } => gone.is_some(),
        }
    }

    /// The replay's position, s since the capture's first frame.
    pub fn position_s(&self) -> f64 {
        match self {
            Source::Replay(r) => r.pos_us / 1e6,
            Source::Live { .. } => 0.0,
        }
    }

    /// Feeds what became due in `dt` of wall time, no further than `pause_at` s.
    pub fn advance(
        &mut self,
        view: &mut BusView,
        dt: Duration,
        pause_at: Option<f64>,
    ) -> Result<()> {
        match self {
            Source::Replay(r) => {
                let cap = pause_at.map_or(f64::INFINITY, |t| t * 1e6);
                if r.speed == 0.0 {
                    for _ in 0..BATCH {
                        let Some(f) = r.next_due(Some(cap))? else {
                            break;
                        };
                        if let Some(first) = r.first_us {
                            r.pos_us = f.time_us.unwrap_or(0).saturating_sub(first) as f64;
                        }
                        Replay::feed(view, &f);
                    }
                    if r.pending.is_some() && cap.is_finite() {
                        r.pos_us = r.pos_us.max(cap);
                    }
                    return Ok(());
                }
                r.pos_us = (r.pos_us + dt.as_secs_f64() * 1e6 * r.speed).min(cap);
                while let Some(f) = r.next_due(Some(r.pos_us))? {
                    Replay::feed(view, &f);
                }
                Ok(())
            }
            Source::Live { rx, gone } => {
                while let Ok(m) = rx.try_recv() {
                    match m {
                        Live::Frame(t, f) => view.on_frame(t, f.id, false, f.payload()),
                        Live::Errors(e, b) => view.on_errors(e, b),
                        Live::Gone(why) => *gone = Some(why),
                    }
                }
                Ok(())
            }
        }
    }

    /// A replay paused: up to and including the next VehicleMotion frame (one tick of motion).
    pub fn step(&mut self, view: &mut BusView) -> Result<()> {
        let Source::Replay(r) = self else {
            return self.advance(view, Duration::ZERO, None);
        };
        while let Some(f) = r.next_due(None)? {
            Replay::feed(view, &f);
            if let Some(first) = r.first_us {
                r.pos_us = f.time_us.unwrap_or(0).saturating_sub(first) as f64;
            }
            if f.id == sig::vehicle_motion::FIRST_ID && !f.extended {
                break;
            }
        }
        Ok(())
    }
}
