//! The NMT slave state machine (CiA 301 §7.3.2) every node runs. Pure: a command's two data
//! bytes in, the state change out; the node sends what the change asks (a boot-up message, a
//! heartbeat with the new state) and starts or stops its PDOs.
//!
//! | state | Start (0x01) | Stop (0x02) | Enter pre-operational (0x80) | Reset node (0x81) / communication (0x82) |
//! | --- | --- | --- | --- | --- |
//! | `Initialising` | — | — | — | — |
//! | `PreOperational` | `Operational` | `Stopped` | stays | `Initialising`, then boot-up, `PreOperational` |
//! | `Operational` | stays | `Stopped` | `PreOperational` | the same |
//! | `Stopped` | `Operational` | stays | `PreOperational` | the same |
//!
//! `Initialising` is left at once, by [`Nmt::boot`], which gives the boot-up message's byte: a
//! node in it hears no command. A command addressed to another node is not this one's; node-ID
//! 0 addresses every node. PDOs go out in `Operational` only; SDO is served in
//! `PreOperational` and `Operational`, and EMCY too; a `Stopped` node sends its heartbeat only.

use serde::Serialize;

/// A node's NMT state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    Initialising,
    PreOperational,
    Operational,
    Stopped,
}

impl State {
    /// The state as a heartbeat carries it (CiA 301 Table 59; 0 is the boot-up message).
    pub fn heartbeat_byte(self) -> u8 {
        match self {
            State::Initialising => 0x00,
            State::Stopped => 0x04,
            State::Operational => 0x05,
            State::PreOperational => 0x7F,
        }
    }

    /// The state a heartbeat byte says, if it is one (the toggle bit, 0x80, is masked).
    pub fn of_heartbeat(b: u8) -> Option<Self> {
        match b & 0x7F {
            0x00 => Some(State::Initialising),
            0x04 => Some(State::Stopped),
            0x05 => Some(State::Operational),
            0x7F => Some(State::PreOperational),
            _ => None,
        }
    }
}

/// An NMT command's specifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    Start,
    Stop,
    EnterPreOperational,
    ResetNode,
    ResetCommunication,
}

impl Command {
    pub fn specifier(self) -> u8 {
        match self {
            Command::Start => 0x01,
            Command::Stop => 0x02,
            Command::EnterPreOperational => 0x80,
            Command::ResetNode => 0x81,
            Command::ResetCommunication => 0x82,
        }
    }

    pub fn of_specifier(cs: u8) -> Option<Self> {
        [
            Command::Start,
            Command::Stop,
            Command::EnterPreOperational,
            Command::ResetNode,
            Command::ResetCommunication,
        ]
        .into_iter()
        .find(|c| c.specifier() == cs)
    }

    /// The command's two data bytes for node `id` (0: every node).
    pub fn bytes(self, id: u8) -> [u8; 2] {
        [self.specifier(), id]
    }
}

/// What a command did to a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtChange {
    /// Not this node's, malformed, or no change of state.
    None,
    /// The node is in a new state (its next heartbeat says so).
    To(State),
    /// The node resets: its application as well (`node`), or its communication only; it then
    /// boots again ([`Nmt::boot`]).
    Reset { node: bool },
}

/// One node's NMT slave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Nmt {
    id: u8,
    state: State,
}

impl Nmt {
    /// Node `id` at power-on, initialising.
    pub fn new(id: u8) -> Self {
        Self {
            id,
            state: State::Initialising,
        }
    }

    pub fn id(&self) -> u8 {
        self.id
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// The end of initialisation: the boot-up message's byte, and the node is pre-operational.
    /// Outside `Initialising` it does nothing (`None`).
    pub fn boot(&mut self) -> Option<u8> {
        if self.state != State::Initialising {
            return None;
        }
        self.state = State::PreOperational;
        Some(State::Initialising.heartbeat_byte())
    }

    /// An NMT command frame's data.
    pub fn on_command(&mut self, data: &[u8]) -> NmtChange {
        let (Some(&cs), Some(&to), 2) = (data.first(), data.get(1), data.len()) else {
            return NmtChange::None;
        };
        let Some(cmd) = Command::of_specifier(cs) else {
            return NmtChange::None;
        };
        if (to != 0 && to != self.id) || self.state == State::Initialising {
            return NmtChange::None;
        }
        let next = match cmd {
            Command::Start => State::Operational,
            Command::Stop => State::Stopped,
            Command::EnterPreOperational => State::PreOperational,
            Command::ResetNode | Command::ResetCommunication => {
                self.state = State::Initialising;
                return NmtChange::Reset {
                    node: cmd == Command::ResetNode,
                };
            }
        };
        if next == self.state {
            return NmtChange::None;
        }
        self.state = next;
        NmtChange::To(next)
    }

    /// PDOs go out (and are taken) in `Operational` only.
    pub fn pdos(&self) -> bool {
        self.state == State::Operational
    }

    /// SDO is served in `PreOperational` and `Operational`.
    pub fn sdo(&self) -> bool {
        matches!(self.state, State::PreOperational | State::Operational)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ID: u8 = 18;

    fn at(state: State) -> Nmt {
        let mut n = Nmt::new(ID);
        n.boot();
        match state {
            State::Initialising => n = Nmt::new(ID),
            State::PreOperational => {}
            State::Operational => {
                n.on_command(&Command::Start.bytes(ID));
            }
            State::Stopped => {
                n.on_command(&Command::Stop.bytes(ID));
            }
        }
        assert_eq!(n.state(), state);
        n
    }

    #[test]
    fn a_node_boots_once_into_pre_operational_and_says_so() {
        let mut n = Nmt::new(ID);
        assert_eq!(n.state(), State::Initialising);
        assert_eq!(n.on_command(&Command::Start.bytes(ID)), NmtChange::None);
        assert_eq!(n.boot(), Some(0x00), "the boot-up message's byte");
        assert_eq!(n.state(), State::PreOperational);
        assert_eq!(n.boot(), None);
        assert!(n.sdo() && !n.pdos());
    }

    #[test]
    fn every_transition_of_the_table() {
        use Command::*;
        use State::*;
        let table = [
            (PreOperational, Start, NmtChange::To(Operational)),
            (PreOperational, Stop, NmtChange::To(Stopped)),
            (PreOperational, EnterPreOperational, NmtChange::None),
            (Operational, Start, NmtChange::None),
            (Operational, Stop, NmtChange::To(Stopped)),
            (
                Operational,
                EnterPreOperational,
                NmtChange::To(PreOperational),
            ),
            (Stopped, Start, NmtChange::To(Operational)),
            (Stopped, Stop, NmtChange::None),
            (Stopped, EnterPreOperational, NmtChange::To(PreOperational)),
        ];
        for (from, cmd, want) in table {
            let mut n = at(from);
            assert_eq!(n.on_command(&cmd.bytes(ID)), want, "{from:?} {cmd:?}");
            let to = match want {
                NmtChange::To(s) => s,
                _ => from,
            };
            assert_eq!(n.state(), to, "{from:?} {cmd:?}");
        }
        for from in [PreOperational, Operational, Stopped] {
            for (cmd, node) in [(ResetNode, true), (ResetCommunication, false)] {
                let mut n = at(from);
                assert_eq!(n.on_command(&cmd.bytes(0)), NmtChange::Reset { node });
                assert_eq!(n.state(), Initialising);
                assert_eq!(n.boot(), Some(0x00), "it boots again");
            }
        }
        assert!(at(Operational).pdos() && !at(Stopped).pdos() && !at(Stopped).sdo());
    }

    #[test]
    fn a_command_for_another_node_or_malformed_changes_nothing() {
        let mut n = at(State::PreOperational);
        for data in [
            &Command::Start.bytes(ID + 1)[..],
            &[0x01][..],
            &[0x01, ID, 0][..],
            &[0x03, ID][..],
            &[][..],
        ] {
            assert_eq!(n.on_command(data), NmtChange::None, "{data:?}");
            assert_eq!(n.state(), State::PreOperational);
        }
        assert_eq!(
            n.on_command(&Command::Start.bytes(0)),
            NmtChange::To(State::Operational),
            "node-ID 0 is every node"
        );
    }

    #[test]
    fn heartbeat_bytes_go_both_ways() {
        for s in [
            State::Initialising,
            State::PreOperational,
            State::Operational,
            State::Stopped,
        ] {
            assert_eq!(State::of_heartbeat(s.heartbeat_byte()), Some(s));
            assert_eq!(State::of_heartbeat(s.heartbeat_byte() | 0x80), Some(s));
        }
        assert_eq!(State::of_heartbeat(0x06), None);
        for c in [0x01, 0x02, 0x80, 0x81, 0x82] {
            assert_eq!(Command::of_specifier(c).map(Command::specifier), Some(c));
        }
    }
}
