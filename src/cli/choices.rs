//! The options that take one of a few words, as clap `ValueEnum`s: clap refuses any other word
//! with the list of those it takes (exit 2), and the run gets a type, not a string.

use clap::ValueEnum;
use emu_brake::config::params::Rail as Curve;
use emu_brake::config::run as opts;
use emu_brake::node::canopen::slave::Startup;
use emu_brake::shell::clock::ClockKind;

/// `--clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Clock {
    Real,
    Virtual,
}

impl From<Clock> for ClockKind {
    fn from(c: Clock) -> Self {
        match c {
            Clock::Real => ClockKind::Real,
            Clock::Virtual => ClockKind::Virtual,
        }
    }
}

/// `threats --rows`: which rows of the matrix to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Rows {
    All,
    Threats,
    Replays,
}

/// `--tick-source`: a timer a role, one for the process, or the bus's SYNC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TickSource {
    PerRole,
    Shared,
    Sync,
}

/// `--phases`: role i of n at i/n of the tick, or every role at its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Phases {
    Staggered,
    Aligned,
}

/// `--sync`: who sends the SYNC with `--tick-source sync`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SyncBy {
    Ccu,
    Rig,
}

/// `--sockets`: one SocketCAN socket for the process, or one a role (kernel-filtered).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Sockets {
    Shared,
    PerRole,
}

/// `--nmt`: who starts the CANopen nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Nmt {
    Master,
    #[value(name = "self")]
    SelfStart,
    Rig,
}

impl From<Nmt> for Startup {
    fn from(n: Nmt) -> Self {
        match n {
            Nmt::Master => Startup::Master,
            Nmt::SelfStart => Startup::SelfStart,
            Nmt::Rig => Startup::Rig,
        }
    }
}

impl From<Sockets> for opts::Sockets {
    fn from(s: Sockets) -> Self {
        match s {
            Sockets::Shared => opts::Sockets::Shared,
            Sockets::PerRole => opts::Sockets::PerRole,
        }
    }
}

impl From<SyncBy> for opts::SyncBy {
    fn from(s: SyncBy) -> Self {
        match s {
            SyncBy::Ccu => opts::SyncBy::Ccu,
            SyncBy::Rig => opts::SyncBy::Rig,
        }
    }
}

impl From<Phases> for opts::Phases {
    fn from(p: Phases) -> Self {
        match p {
            Phases::Staggered => opts::Phases::Staggered,
            Phases::Aligned => opts::Phases::Aligned,
        }
    }
}

/// `--rail`: the adhesion model's line curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "lower")]
pub enum Rail {
    Dry,
    Wet,
    Low,
}

impl From<Rail> for Curve {
    fn from(r: Rail) -> Self {
        match r {
            Rail::Dry => Curve::Dry,
            Rail::Wet => Curve::Wet,
            Rail::Low => Curve::Low,
        }
    }
}
