//! The options that take one of a few words, as clap `ValueEnum`s: clap refuses any other word
//! with the list of those it takes (exit 2), and the run gets a type, not a string.

use clap::ValueEnum;
use emu_brake::config::params::Rail;
use emu_brake::config::run as opts;
use emu_brake::node::canopen::slave::Startup;
use emu_brake::shell::clock::ClockKind;

/// `--clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClockArg {
    Real,
    Virtual,
}

impl From<ClockArg> for ClockKind {
    fn from(c: ClockArg) -> Self {
        match c {
            ClockArg::Real => ClockKind::Real,
            ClockArg::Virtual => ClockKind::Virtual,
        }
    }
}

/// `threats --rows`: which rows of the matrix to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RowsArg {
    All,
    Threats,
    Replays,
}

/// `--tick-source`: a timer a role, one for the process, or the bus's SYNC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TickSourceArg {
    PerRole,
    Shared,
    Sync,
}

/// `--phases`: role i of n at i/n of the tick, or every role at its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PhasesArg {
    Staggered,
    Aligned,
}

/// `--sync`: who sends the SYNC with `--tick-source sync`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SyncByArg {
    Ccu,
    Rig,
}

/// `--sockets`: one SocketCAN socket for the process, or one a role (kernel-filtered).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SocketsArg {
    Shared,
    PerRole,
}

/// `--nmt`: who starts the CANopen nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NmtArg {
    Master,
    #[value(name = "self")]
    SelfStart,
    Rig,
}

impl From<NmtArg> for Startup {
    fn from(n: NmtArg) -> Self {
        match n {
            NmtArg::Master => Startup::Master,
            NmtArg::SelfStart => Startup::SelfStart,
            NmtArg::Rig => Startup::Rig,
        }
    }
}

impl From<SocketsArg> for opts::Sockets {
    fn from(s: SocketsArg) -> Self {
        match s {
            SocketsArg::Shared => opts::Sockets::Shared,
            SocketsArg::PerRole => opts::Sockets::PerRole,
        }
    }
}

impl From<SyncByArg> for opts::SyncBy {
    fn from(s: SyncByArg) -> Self {
        match s {
            SyncByArg::Ccu => opts::SyncBy::Ccu,
            SyncByArg::Rig => opts::SyncBy::Rig,
        }
    }
}

impl From<PhasesArg> for opts::Phases {
    fn from(p: PhasesArg) -> Self {
        match p {
            PhasesArg::Staggered => opts::Phases::Staggered,
            PhasesArg::Aligned => opts::Phases::Aligned,
        }
    }
}

/// `--rail`: the adhesion model's line curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "lower")]
pub enum RailArg {
    Dry,
    Wet,
    Low,
}

impl From<RailArg> for Rail {
    fn from(r: RailArg) -> Self {
        match r {
            RailArg::Dry => Rail::Dry,
            RailArg::Wet => Rail::Wet,
            RailArg::Low => Rail::Low,
        }
    }
}
