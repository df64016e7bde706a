//! The in-process bus's delivery, part of the I/O shell: every port has an inbox, and a frame
//! sent is put only into the inboxes whose filter takes it, all of them under one lock, so that
//! every port sees the frames in one global order, as on a real bus.
//!
//! A broadcast channel gave the same order, but every port read (and woke on) every frame on the
//! bus and threw away what its filter did not take: that was a third of a virtual run's work.

use super::bus::Stamped;
use super::tap::SharedTap;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use tokio::sync::Notify;

/// Frames an inbox holds before the oldest are lost (a port that stopped reading).
const CAPACITY: usize = 1 << 16;

/// A lock whose holder panicked still guards whole values here (a queue, a list): go on with it.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

#[derive(Debug, Default)]
struct Pending {
    frames: VecDeque<Stamped>,
    lost: u64,
    /// Its port waits for a frame ([`End::ready`]): only then does a push notify. A role's
    /// port is read at its ticks and never waits, so a notify for it would be a permit wasted
    /// at every frame.
    armed: bool,
}

#[derive(Debug)]
pub(super) struct Inbox {
    port: usize,
    echo: bool,
    /// The IDs it takes (`None`: every frame).
    ids: Option<Vec<u32>>,
    pending: Mutex<Pending>,
    ready: Notify,
}

impl Inbox {
    fn push(&self, s: Stamped) {
        let armed = {
            let mut q = lock(&self.pending);
            if q.frames.len() >= CAPACITY {
                q.frames.pop_front();
                q.lost += 1;
            }
            q.frames.push_back(s);
            std::mem::take(&mut q.armed)
        };
        if armed {
            self.ready.notify_one();
        }
    }
}

/// Who takes what: the inboxes without a filter, and for each ID the inboxes that asked for it,
/// so that a frame is offered only to its receivers.
#[derive(Debug, Default)]
struct Routes {
    every: Vec<Arc<Inbox>>,
    by_id: Vec<Vec<Arc<Inbox>>>,
}

impl Routes {
    fn add(&mut self, inbox: &Arc<Inbox>) {
        let Some(ids) = &inbox.ids else {
            self.every.push(inbox.clone());
            return;
        };
        for id in ids {
            let id = *id as usize;
            if self.by_id.len() <= id {
                self.by_id.resize_with(id + 1, Vec::new);
            }
            if let Some(to) = self.by_id.get_mut(id) {
                to.push(inbox.clone());
            }
        }
    }

    fn remove(&mut self, inbox: &Arc<Inbox>) {
        let other = |i: &Arc<Inbox>| !Arc::ptr_eq(i, inbox);
        self.every.retain(other);
        for to in &mut self.by_id {
            to.retain(other);
        }
    }
}

/// The inboxes of one bus.
#[derive(Debug, Clone, Default)]
pub(super) struct Hub {
    routes: Arc<Mutex<Routes>>,
    /// A test's instruments, between the senders and the inboxes.
    tap: Option<SharedTap>,
}

impl Hub {
    /// A hub whose frames pass through `tap`.
    pub(super) fn tapped(tap: SharedTap) -> Self {
        Self {
            tap: Some(tap),
            ..Self::default()
        }
    }

    /// A new port's inbox: it gets the frames sent from now on.
    pub(super) fn attach(&self, port: usize, echo: bool, ids: Option<&[u32]>) -> End {
        let mut ids = ids.map(<[u32]>::to_vec);
        if let Some(ids) = &mut ids {
            // An ID asked for twice would deliver its frames twice.
            ids.sort_unstable();
            ids.dedup();
        }
        let inbox = Arc::new(Inbox {
            port,
            echo,
            ids,
            pending: Mutex::new(Pending::default()),
            ready: Notify::new(),
        });
        lock(&self.routes).add(&inbox);
        End {
            hub: self.clone(),
            inbox,
        }
    }

    /// Puts a frame into every inbox that takes it; the one lock over all of them is the bus's
    /// arbitration: two senders' frames reach every port in the same order.
    pub(super) fn deliver(&self, s: Stamped) {
        match &self.tap {
            Some(tap) => tap.lock().sent(s, &mut |s| self.route(s)),
            None => self.route(s),
        }
    }

    /// What the tap held back of ticks before `now_s` (all of it with `None`) goes on the bus.
    pub(super) fn release_before(&self, now_s: Option<f64>) {
        if let Some(tap) = &self.tap {
            tap.lock().release(now_s, &mut |s| self.route(s));
        }
    }

    /// The reader of `port` acted on `s`: the tap's ledger.
    pub(super) fn acted(&self, port: usize, o: super::bus::Origin) {
        if let Some(tap) = &self.tap {
            tap.lock().acted(port, o);
        }
    }

    fn route(&self, s: Stamped) {
        let routes = lock(&self.routes);
        let some = routes
            .by_id
            .get(s.frame.id as usize)
            .map_or(&[][..], Vec::as_slice);
        for inbox in routes.every.iter().chain(some) {
            if s.from != inbox.port || inbox.echo {
                inbox.push(s);
            }
        }
    }
}

/// A port's end of the hub; dropping it detaches the inbox.
#[derive(Debug)]
pub(super) struct End {
    hub: Hub,
    inbox: Arc<Inbox>,
}

impl End {
    /// Moves every frame waiting to the back of `into` (one lock for all of them, and no
    /// allocation once both queues have grown); the frames lost since the last call.
    pub(super) fn take_all(&self, into: &mut VecDeque<Stamped>) -> u64 {
        let mut q = lock(&self.inbox.pending);
        if into.is_empty() {
            std::mem::swap(into, &mut q.frames);
        } else {
            into.extend(q.frames.drain(..));
        }
        std::mem::take(&mut q.lost)
    }

    /// Before a read at node time `now`: what a shuffling hub held of earlier ticks goes on the
    /// bus (the clock is read only then).
    pub(super) fn release_held(&self, now: impl Fn() -> f64) {
        if self.hub.tap.is_some() {
            self.hub.release_before(Some(now()));
        }
    }

    /// At the end of a run: everything a shuffling hub holds goes on the bus.
    pub(super) fn release_all(&self) {
        self.hub.release_before(None);
    }

    /// Until a frame may be waiting. The waiter is registered before the port is armed, under
    /// the queue's lock, so a frame pushed at any point after the check wakes it.
    pub(super) async fn ready(&self) {
        let notified = self.inbox.ready.notified();
        let mut notified = std::pin::pin!(notified);
        notified.as_mut().enable();
        {
            let mut q = lock(&self.inbox.pending);
            if !q.frames.is_empty() {
                return;
            }
            q.armed = true;
        }
        notified.await;
    }
}

impl Drop for End {
    fn drop(&mut self) {
        lock(&self.hub.routes).remove(&self.inbox);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame::Frame;

    fn stamped(from: usize, id: u32, n: u8) -> Stamped {
        Stamped {
            t_s: 0.0,
            frame: Frame::from_parts(id, &[n]).unwrap(),
            from,
        }
    }

    fn ids(end: &End) -> Vec<(u32, u8)> {
        let mut q = VecDeque::new();
        end.take_all(&mut q);
        q.iter().map(|s| (s.frame.id, s.frame.data[0])).collect()
    }

    #[test]
    fn each_port_gets_what_its_filter_takes_once_in_the_order_sent() {
        let hub = Hub::default();
        let all = hub.attach(1, false, None);
        let some = hub.attach(2, true, Some(&[5, 7, 5]));
        for (from, id, n) in [(2, 5, 0), (1, 6, 1), (3, 7, 2), (1, 5, 3)] {
            hub.deliver(stamped(from, id, n));
        }
        assert_eq!(ids(&all), [(5, 0), (7, 2)], "not its own frames");
        assert_eq!(
            ids(&some),
            [(5, 0), (7, 2), (5, 3)],
            "an ID asked twice comes once"
        );
    }

    #[test]
    fn a_port_that_went_away_is_no_longer_delivered_to() {
        let hub = Hub::default();
        let a = hub.attach(1, false, Some(&[5]));
        let b = hub.attach(2, false, None);
        drop(a);
        drop(b);
        let routes = lock(&hub.routes);
        assert!(routes.every.is_empty());
        assert!(routes.by_id.iter().all(Vec::is_empty));
    }

    #[test]
    fn an_inbox_nobody_reads_loses_its_oldest_frames_and_counts_them() {
        let hub = Hub::default();
        let end = hub.attach(1, false, None);
        for i in 0..CAPACITY + 3 {
            hub.deliver(stamped(2, 5, (i % 251) as u8));
        }
        let mut q = VecDeque::new();
        assert_eq!(end.take_all(&mut q), 3);
        assert_eq!(q.len(), CAPACITY);
        assert_eq!(q.front().map(|s| s.frame.data[0]), Some(3));
        assert_eq!(end.take_all(&mut q), 0, "counted once");
    }
}
