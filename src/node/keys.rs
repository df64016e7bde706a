//! Who signs with which key: one AES-128 key per sender (the CCU, each EBCU, each TCU, the
//! vehicle), named as in the key file (`CCU`, `EBCU03`, `TCU07`, `Vehicle`). A key the file
//! does not name is derived from its master key: AES-CMAC(master, "emu-brake key " + name),
//! a one-block SP 800-108 derivation through the same crate. Without a key file the master is
//! the built-in demo key, which is public: a run on a real interface warns of it.

use super::role::{NodeConfig, RoleId, Tick};
use crate::model::Model;
use crate::wire::frame::Frame;
use crate::wire::secoc::{Authenticator, Freshness, Key};
use crate::wire::{MessageDef, sig};
use aes::Aes128;
use cmac::{Cmac, Mac};

/// The built-in demo master key: public, for runs on the virtual bus and rigs that say so.
pub const DEMO_MASTER: Key = Key(*b"emu-brake demo!!");

/// A train's keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Keys {
    master: Key,
    named: Vec<(String, Key)>,
    /// The demo master key is in use.
    pub demo: bool,
}

impl Default for Keys {
    fn default() -> Self {
        Self::demo()
    }
}

impl Keys {
    pub fn demo() -> Self {
        Self {
            master: DEMO_MASTER,
            named: Vec::new(),
            demo: true,
        }
    }

    /// Keys from a master key and keys named per sender (a key file's).
    pub fn new(master: Option<Key>, named: Vec<(String, Key)>) -> Self {
        Self {
            demo: master.is_none(),
            master: master.unwrap_or(DEMO_MASTER),
            named,
        }
    }

    /// The key of the sender named `name` (`RoleId::key_name`).
    pub fn key_of(&self, name: &str) -> Key {
        if let Some((_, k)) = self.named.iter().find(|(n, _)| n == name) {
            return *k;
        }
        let mut m = Cmac::<Aes128>::new(&self.master.0.into());
        m.update(b"emu-brake key ");
        m.update(name.as_bytes());
        Key(m.finalize().into_bytes().into())
    }
}

/// What a run's roles authenticate with: the keys, the run's freshness, and how many ticks
/// older than its stamp a frame may be (0 on the virtual bus, where a frame is stamped with
/// its sender's tick; more on SocketCAN, where it is stamped with its arrival).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Auth {
    pub keys: Keys,
    pub fresh: Freshness,
    pub window: u64,
}

impl Auth {
    pub fn of(&self, sender: RoleId) -> Authenticator {
        Authenticator::new(&self.keys.key_of(&sender.key_name()), self.fresh.session)
    }
}

/// A role's signing key and its run's freshness: every frame it sends leaves signed.
#[derive(Debug, Clone, Default)]
pub struct Signer {
    key: Option<Authenticator>,
    fresh: Freshness,
}

impl Signer {
    pub fn new(id: RoleId, cfg: &NodeConfig) -> Self {
        Self {
            key: Some(cfg.auth.of(id)),
            fresh: cfg.auth.fresh,
        }
    }

    /// Signs `f`, sent at tick `k`, if its message is authenticated (the rig's plain
    /// DriverCommand is not).
    pub fn sign(&mut self, k: Tick, f: &mut Frame) {
        if let (Some(a), Some(m)) = (&mut self.key, MessageDef::by_id(f.id)) {
            a.sign(m, self.fresh, k.0, f);
        }
    }
}

/// The role that sends `id` in a train of `model` (the DBC's transmitter and instance).
pub fn sender(id: u32, model: &Model) -> Option<RoleId> {
    let pos = |ids: &[u32]| ids.iter().position(|&i| i == id);
    if let Some(service) = super::canopen::cob::sender(id) {
        return service;
    }
    if id == sig::brake_command::FIRST_ID || id == sig::node_status::CCU_ID {
        return Some(RoleId::Ccu);
    }
    if id == sig::vehicle_motion::FIRST_ID
        || id == sig::node_status::VEHICLE_ID
        || pos(sig::rail_adhesion::IDS).is_some()
    {
        return Some(RoleId::Vehicle);
    }
    if id == sig::driver_command::FIRST_ID || id == sig::driver_command_auth::FIRST_ID {
        return Some(RoleId::Driver);
    }
    if let Some(u) = pos(sig::unit_brake_command::IDS).or(pos(sig::node_status::EBCU_IDS)) {
        return Some(RoleId::Ebcu(u + 1));
    }
    if let Some(c) = pos(sig::electric_brake_feedback::IDS).or(pos(sig::node_status::TCU_IDS)) {
        return Some(RoleId::Tcu(c + 1));
    }
    let car = pos(sig::car_brake_status::IDS)?;
    Some(RoleId::Ebcu(model.consist.unit_of(car)? + 1))
}

/// The authenticator of the sender of `msg`, if it is authenticated.
pub fn verifier(msg: &MessageDef, model: &Model, auth: &Auth) -> Option<Authenticator> {
    msg.secoc?;
    Some(auth.of(sender(msg.id, model)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_sender_has_its_own_key_and_a_named_one_wins() {
        let k = Keys::demo();
        assert_ne!(k.key_of("EBCU01"), k.key_of("EBCU02"));
        assert_eq!(k.key_of("CCU"), Keys::demo().key_of("CCU"));
        let own = Keys::new(Some(Key([1; 16])), vec![("CCU".into(), Key([9; 16]))]);
        assert_eq!(own.key_of("CCU"), Key([9; 16]));
        assert_ne!(own.key_of("Vehicle"), k.key_of("Vehicle"));
        assert!(!own.demo);
    }

    #[test]
    fn every_message_has_a_sender_and_only_the_rigs_desk_and_the_services_are_not_authenticated() {
        let cfg = crate::node::lockstep::fixtures::config();
        let auth = Auth::default();
        for m in crate::wire::MESSAGES {
            let car = sig::car_brake_status::IDS.iter().position(|&i| i == m.id);
            // CarBrakeStatus of a car the train does not have has no sender in it.
            if car.is_some_and(|c| c >= cfg.model.consist.cars()) {
                continue;
            }
            // A rig's SDO client sends the requests.
            if m.family() == "SdoRx" {
                assert_eq!(sender(m.id, &cfg.model), None, "{}", m.name);
                continue;
            }
            assert!(sender(m.id, &cfg.model).is_some(), "{}", m.name);
            assert_eq!(
                verifier(m, &cfg.model, &auth).is_some(),
                m.name != "DriverCommand" && !crate::node::canopen::cob::is_service(m.id),
                "{}",
                m.name
            );
        }
        assert_eq!(
            sender(sig::car_brake_status::IDS[2], &cfg.model),
            Some(RoleId::Ebcu(2))
        );
    }
}
