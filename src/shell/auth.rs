//! What a run's roles sign and verify with (`wire::secoc`): the keys, the freshness of this
//! run's clock, and the window a frame may be older than its stamp.

use super::clock::{ClockKind, Epoch};
use crate::config::run::{BusChoice, RunOptions};
use crate::model::Model;
use crate::node::NodeConfig;
use crate::node::keys::Auth;
use crate::wire::secoc::Freshness;
use std::sync::Arc;

/// The node's configuration for a run; warns when the public demo key signs on an interface.
pub(super) fn node_config(model: &Arc<Model>, opts: &RunOptions, epoch: &Epoch) -> NodeConfig {
    let auth = auth(opts, epoch);
    if auth.keys.demo && !opts.bus.is_virtual() {
        tracing::warn!(
            "signing with the built-in demo key, which is public: give --key-file on a rig"
        );
    }
    NodeConfig {
        timeout_ticks: opts.timeout_ticks,
        max_lost: opts.max_lost,
        tcu_time_constant_s: opts.tcu_time_constant_s,
        auth: Arc::new(auth),
        nmt: opts.nmt,
        sync_pdos: opts.sync_ticks(),
        ..NodeConfig::new(model.clone(), opts.tick_s, opts.v0_kmh)
    }
}

/// The run's keys and freshness (`wire::secoc`): on the real clock the epoch's index on the
/// Unix time's tick grid, and session 0, so that processes on one clock agree; on the virtual
/// clock a session drawn now. A frame on SocketCAN is stamped with its arrival, up to 2 ticks
/// after its sender's tick on a busy host; on the virtual bus with its sender's tick.
fn auth(opts: &RunOptions, epoch: &Epoch) -> Auth {
    let base = match opts.clock {
        // SYNC's index is the bus's, from 1: processes on one bus share `--session`.
        _ if opts.sync_ticks() => 0,
        ClockKind::Real => epoch.grid_index(opts.tick_s),
        ClockKind::Virtual => 0,
    };
    let session = opts.session.unwrap_or_else(|| match opts.clock {
        ClockKind::Real if !opts.sync_ticks() => 0,
        _ => super::clock::random_u64(),
    });
    let window = match opts.bus {
        BusChoice::Virtual => 0,
        BusChoice::Iface { .. } => 2,
    };
    Auth {
        keys: opts.keys.clone(),
        fresh: Freshness { session, base },
        window,
    }
}
