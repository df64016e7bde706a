//! The injector, part of the I/O shell: a log's frames and the babblers' frames put on the
//! bus at their node times, from a port whose frames the bus marks as injected.

use super::bus::Port;
use super::clock::Epoch;
use super::options::RunOptions;
use super::run::Stop;
use crate::wire::babble::Babbler;
use crate::wire::frame::Frame;
use std::time::Duration;
use tokio::sync::watch;

/// Puts the injected frames on the bus at their log times, as canplayer would, and the
/// babblers' frames at theirs, in one time order.
pub(super) fn spawn_injector(
    opts: &RunOptions,
    mut port: Port,
    epoch: Epoch,
    mut stop: watch::Receiver<Stop>,
) -> tokio::task::JoinHandle<()> {
    let inject = opts.inject.clone();
    let mut babblers: Vec<(u64, Frame, Babbler)> = opts
        .babblers
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut b = Babbler::new(*s, opts.babble_seed.wrapping_add(i as u64));
            let (t, f) = b.next_frame();
            (t, f, b)
        })
        .collect();
    tokio::spawn(async move {
        let mut logged = inject.iter().peekable();
        loop {
            let log_t = logged.peek().map(|f| f.time_us.unwrap_or(0));
            let babble = babblers.iter_mut().min_by_key(|b| b.0);
            let (t_us, frame) = match (log_t, babble) {
                (Some(t), Some(b)) if b.0 < t => {
                    let out = (b.0, Some(b.1));
                    (b.0, b.1) = b.2.next_frame();
                    out
                }
                (Some(t), _) => {
                    let f = logged.next();
                    (t, f.and_then(|f| Frame::from_parts(f.id, &f.data)))
                }
                (None, Some(b)) => {
                    let out = (b.0, Some(b.1));
                    (b.0, b.1) = b.2.next_frame();
                    out
                }
                (None, None) => return,
            };
            let t = t_us as f64 / 1e6;
            tokio::select! {
                _ = stop.changed() => return,
                _ = tokio::time::sleep_until(epoch.tokio + Duration::from_secs_f64(t)) => {}
            }
            if let Some(fr) = frame {
                port.send(t, fr).await;
            }
        }
    })
}
