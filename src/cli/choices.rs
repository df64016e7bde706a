//! The options that take one of a few words, as clap `ValueEnum`s: clap refuses any other word
//! with the list of those it takes (exit 2), and the run gets a type, not a string.

use clap::ValueEnum;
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
