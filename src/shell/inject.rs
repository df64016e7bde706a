//! The injector, part of the I/O shell: a capture's frames and the babblers' frames put on the
//! bus at their node times, from a port whose frames the bus marks as injected. The capture is
//! read as the run goes (64 KiB at a time), so that memory stays flat for a log of any size.

use super::bus::Port;
use super::capture::CaptureReader;
use super::clock::Epoch;
use super::run::Stop;
use crate::config::run::RunOptions;
use crate::harness::babble::Babbler;
use crate::wire::candump::LogFrame;
use crate::wire::frame::Frame;
use serde::Serialize;
use std::time::Duration;
use tokio::sync::watch;

/// What the injector put on the bus, and what a bus of 11-bit data frames cannot carry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct InjectStats {
    pub sent: u64,
    /// Error frames (CAN_ERR_FLAG) in the log: not sent (the node's ports count those a
    /// SocketCAN controller reports).
    pub error_frames: u64,
    /// 29-bit frames in the log: not sent (the DBC is 11-bit).
    pub extended: u64,
}

use crate::wire::candump::CAN_ERR_FLAG;

/// The log's next frame, its node time in µs (`None` at its end, or at a read error, which
/// the options' check of the whole file has ruled out).
fn next_logged(r: &mut Option<CaptureReader>, t0_us: u64) -> Option<(u64, LogFrame)> {
    let f = r.as_mut()?.next()?.ok()?;
    Some((f.time_us.unwrap_or(t0_us).saturating_sub(t0_us), f))
}

/// Puts the injected frames on the bus at their log times, as canplayer would, and the
/// babblers' frames at theirs, in one time order.
pub(super) fn spawn_injector(
    opts: &RunOptions,
    mut port: Port,
    epoch: Epoch,
    mut stop: watch::Receiver<Stop>,
) -> tokio::task::JoinHandle<InjectStats> {
    let h = &opts.harness;
    let t0 = h.inject.as_ref().map_or(0, |i| i.t0_us);
    let mut reader = h
        .inject
        .as_ref()
        .and_then(|i| CaptureReader::open(&i.path).ok());
    let mut babblers: Vec<(u64, Frame, Babbler)> = h
        .babblers
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut b = Babbler::new(*s, h.babble_seed.wrapping_add(i as u64));
            let (t, f) = b.next_frame();
            (t, f, b)
        })
        .collect();
    tokio::spawn(async move {
        let mut stats = InjectStats::default();
        let mut logged = next_logged(&mut reader, t0);
        loop {
            let babble = babblers.iter_mut().min_by_key(|b| b.0);
            let (t_us, frame) = match (&logged, babble) {
                (Some((t, _)), Some(b)) if b.0 < *t => {
                    let out = (b.0, Some(b.1));
                    (b.0, b.1) = b.2.next_frame();
                    out
                }
                (Some((t, f)), _) => {
                    let out = (*t, carried(f, &mut stats));
                    logged = next_logged(&mut reader, t0);
                    out
                }
                (None, Some(b)) => {
                    let out = (b.0, Some(b.1));
                    (b.0, b.1) = b.2.next_frame();
                    out
                }
                (None, None) => return stats,
            };
            let t = t_us as f64 / 1e6;
            tokio::select! {
                _ = stop.changed() => return stats,
                _ = tokio::time::sleep_until(epoch.tokio + Duration::from_secs_f64(t)) => {}
            }
            if let Some(fr) = frame {
                port.send(t, fr).await;
                stats.sent += 1;
            }
        }
    })
}

/// The frame a logged line puts on the bus, or the count of what it cannot carry.
fn carried(f: &LogFrame, stats: &mut InjectStats) -> Option<Frame> {
    if f.id & CAN_ERR_FLAG != 0 {
        stats.error_frames += 1;
        return None;
    }
    if f.extended {
        stats.extended += 1;
        return None;
    }
    f.frame()
}
