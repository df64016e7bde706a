//! The CCU forming the train on the bus (`--consist auto`, issue 31). What it hears of each
//! node's heartbeat (`canopen::watch`) becomes what `Inauguration` is told: a unit's EBCU
//! booted or fell silent, a TCU was heard or fell silent. Each unit that boots is read by SDO
//! (its 0x2200); once formed, the train is written into the vehicle (0x2211, 0x2210) and the
//! train's nodes, the vehicle and the desk are started, one NMT command each.
//!
//! | step | done when | then |
//! | --- | --- | --- |
//! | reading a unit | its six sub-indices read | `Described` (or `Unreadable`) |
//! | formed | the vehicle took the train | every node of the train started |
//! | formed | a write failed | `FormationRefused`: nothing is started |

use crate::node::canopen::cob;
use crate::node::canopen::nmt::Command;
use crate::node::canopen::own;
use crate::node::canopen::sdo_client::{Reply, SdoClient, Transfer};
use crate::node::canopen::watch::NodeWatch;
use crate::node::formation;
use crate::node::inauguration::{
    Decision, Described, Formed, Inauguration, News, Refusal, Unanswered,
};
use crate::node::liveness::Liveness;
use crate::node::role::Tick;

pub(super) const VEHICLE: u8 = 2;
pub(super) const DESK: u8 = 3;
const EBCUS: std::ops::RangeInclusive<u8> = 16..=31;
const TCUS: std::ops::RangeInclusive<u8> = 32..=63;
/// A unit's description: kind, first car slot, four masses.
const SUBS: u8 = 6;

/// The nodes a forming CCU hears: the vehicle, the desk, every EBCU and TCU slot.
pub(super) fn watched() -> impl Iterator<Item = u8> {
    [VEHICLE, DESK].into_iter().chain(EBCUS).chain(TCUS)
}

/// The SDO servers it reads and writes: every EBCU slot and the vehicle.
pub(super) fn servers() -> impl Iterator<Item = u8> {
    EBCUS.chain([VEHICLE])
}

/// What a tick of forming asks of the CCU.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum TrainNews {
    Quiet,
    Formed(Formed),
    Refused(Refusal),
    InMotion(u8),
    /// The vehicle took the train, and these nodes were started.
    Started,
}

#[derive(Debug, Clone)]
pub(super) struct Forming {
    inaug: Inauguration,
    client: SdoClient,
    /// Each watched node's boot-ups counted so far, and whether it is heard now (by node-ID).
    boots: Vec<u64>,
    alive: u128,
    /// Heartbeats missed for this many alive ticks: the node fell silent.
    silence: u64,
    /// The descriptions being read, by EBCU node-ID.
    reading: Vec<(u8, Described, u8)>,
    /// The nodes to start once the vehicle took the train.
    to_start: Option<Vec<u8>>,
    train: Option<Formed>,
    /// The CCU is the NMT master (`--nmt master`); otherwise a rig's master starts the nodes.
    starts: bool,
}

impl Forming {
    /// `settle`: the quiet ticks before a train forms; `silence`: the alive ticks without a
    /// heartbeat after which a node has left; `timeout`: ticks an SDO server has to answer.
    pub(super) fn new(settle: u64, silence: u64, timeout: u64, starts: bool) -> Self {
        Self {
            inaug: Inauguration::new(settle),
            client: SdoClient::new(timeout),
            boots: vec![0; 128],
            alive: 0,
            silence,
            reading: Vec::new(),
            to_start: None,
            train: None,
            starts,
        }
    }

    pub(super) fn train(&self) -> Option<&Formed> {
        self.train.as_ref()
    }

    /// The heartbeats heard, as joins and leaves.
    fn poll(&mut self, watch: &NodeWatch, live: &Liveness, standing: bool) {
        for h in &watch.nodes {
            let n = h.node;
            let bit = 1u128 << (n & 127);
            let booted = self
                .boots
                .get(usize::from(n))
                .is_some_and(|b| h.boot_ups > *b);
            if let Some(b) = self.boots.get_mut(usize::from(n)) {
                *b = h.boot_ups;
            }
            let heard = h.last_at.is_some_and(|t| live.since(t) <= self.silence);
            let was = self.alive & bit != 0;
            self.alive = if heard {
                self.alive | bit
            } else {
                self.alive & !bit
            };
            if EBCUS.contains(&n) && (booted || (heard && !was)) {
                self.inaug.heard(News::Booted { node: n }, standing);
                self.read(n);
            } else if EBCUS.contains(&n) && was && !heard {
                self.client.forget(n);
                self.reading.retain(|r| r.0 != n);
                self.inaug.heard(News::Silent { node: n }, standing);
            } else if TCUS.contains(&n) && heard != was {
                let alive = heard;
                self.inaug.heard(News::Tcu { node: n, alive }, standing);
            } else if booted && (n == VEHICLE || n == DESK) {
                self.rejoined(n);
            }
        }
    }

    /// The vehicle or the desk booted again: a formed train takes it back. A vehicle that
    /// comes late (or again) is written the train, and then the whole train is started.
    fn rejoined(&mut self, n: u8) {
        let Some(t) = self.train.clone() else {
            return;
        };
        if n == VEHICLE {
            self.configure(&t);
            self.to_start = Some(train_nodes(&t));
        } else {
            self.to_start.get_or_insert_with(Vec::new).push(n);
        }
    }

    fn read(&mut self, node: u8) {
        self.client.forget(node);
        self.reading.retain(|r| r.0 != node);
        let blank = Described {
            kind: String::new(),
            first_car: 0,
            mass_g: [0; 4],
        };
        self.reading.push((node, blank, 0));
        for sub in 1..=SUBS {
            self.client.ask(Transfer {
                node,
                index: own::UNIT,
                sub,
                write: None,
            });
        }
    }

    /// The train into the vehicle: each car's mass, each unit, then the count, which commits.
    fn configure(&mut self, t: &Formed) {
        let w = |index, sub, v: u32, n: u8| Transfer {
            node: VEHICLE,
            index,
            sub,
            write: Some((v, n)),
        };
        for (i, g) in t.mass_g.iter().enumerate() {
            self.client.ask(w(own::TRAIN_MASS, i as u8 + 1, *g, 4));
        }
        for (i, (u, p)) in t.consist.units().iter().zip(&t.places).enumerate() {
            self.client
                .ask(w(own::TRAIN, i as u8 + 1, formation::pack(*p, &u.kinds), 4));
        }
        self.client.ask(w(own::TRAIN, 0, t.places.len() as u32, 1));
    }

    /// A response on an SDO channel the client hears; whether it answered a request.
    pub(super) fn on_response(
        &mut self,
        id: u32,
        data: &[u8],
        standing: bool,
    ) -> Option<TrainNews> {
        let node = cob::sdo_tx_node(id)?;
        match self.client.on_response(node, data) {
            Reply::Twice { node } if EBCUS.contains(&node) => {
                self.inaug.heard(News::Twice { node }, standing);
                None
            }
            Reply::Twice { .. } => None,
            Reply::Stray { .. } => None,
            r => self.replied(r, standing),
        }
    }

    fn replied(&mut self, r: Reply, standing: bool) -> Option<TrainNews> {
        match r {
            Reply::Done { job, value, len } if job.index == own::UNIT => {
                let i = self.reading.iter().position(|x| x.0 == job.node)?;
                let (_, d, got) = self.reading.get_mut(i)?;
                match job.sub {
                    1 => {
                        let b = value.to_le_bytes();
                        d.kind = String::from_utf8_lossy(&b[..usize::from(len.min(4))]).into();
                    }
                    2 => d.first_car = value as usize,
                    s => {
                        if let Some(m) = d.mass_g.get_mut(usize::from(s) - 3) {
                            *m = value;
                        }
                    }
                }
                *got += 1;
                if *got == SUBS {
                    let (node, unit, _) = self.reading.remove(i);
                    self.inaug.heard(News::Described { node, unit }, standing);
                }
                None
            }
            Reply::Failed { job, abort } if job.index == own::UNIT => {
                self.client.forget(job.node);
                self.reading.retain(|x| x.0 != job.node);
                let why = match abort {
                    Some(abort) => Unanswered::Aborted {
                        sub: job.sub,
                        abort,
                    },
                    None => Unanswered::Silent { sub: job.sub },
                };
                let node = job.node;
                self.inaug.heard(News::Unreadable { node, why }, standing);
                None
            }
            Reply::Failed { job, abort } => {
                // The vehicle did not take the train: nothing starts.
                self.client.forget(VEHICLE);
                self.to_start = None;
                Some(TrainNews::Refused(Refusal::NotTaken {
                    node: job.node,
                    index: job.index,
                    sub: job.sub,
                    abort,
                }))
            }
            _ => None,
        }
    }

    /// Tick `k`: what the bus said, the client's next request, and what the train came to.
    pub(super) fn tick(
        &mut self,
        k: Tick,
        (watch, live): (&NodeWatch, &Liveness),
        standing: bool,
        send: &mut dyn FnMut(u32, &[u8]),
    ) -> TrainNews {
        self.poll(watch, live, standing);
        if let Some(r) = self.client.tick(k, &mut |id, d| send(id, &d))
            && let Some(o) = self.replied(r, standing)
        {
            return o;
        }
        if self.client.idle()
            && let Some(nodes) = self.to_start.take()
        {
            for n in nodes.into_iter().filter(|_| self.starts) {
                send(cob::NMT, &Command::Start.bytes(n));
            }
            return TrainNews::Started;
        }
        match self.inaug.tick() {
            Decision::Same => TrainNews::Quiet,
            Decision::Formed(t) => {
                self.configure(&t);
                self.to_start = Some(train_nodes(&t));
                self.train = Some(t.clone());
                TrainNews::Formed(t)
            }
            Decision::Refused(r) => {
                self.train = None;
                self.to_start = None;
                TrainNews::Refused(r)
            }
            Decision::ChangedInMotion { node } => TrainNews::InMotion(node),
        }
    }
}

/// The nodes a formed train starts: the vehicle, the desk, each unit's EBCU and TCUs.
fn train_nodes(t: &Formed) -> Vec<u8> {
    let mut nodes = vec![VEHICLE, DESK];
    nodes.extend(&t.nodes);
    nodes.extend(t.tcus());
    nodes
}
