//! Unit tests of the plan: faults and units checked against the consist, and the roles built.

use super::*;

#[test]
fn a_fault_on_a_trailer_or_a_missing_car_says_which() {
    let c = Consist::tm_mmt();
    let e = crate::config::grammar::fault("tcu:1@1")
        .unwrap()
        .check(&c)
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("car 1 of consist TM+MMT is a trailer"),
        "{e}"
    );
    let e = crate::config::grammar::fault("tcu:99@1")
        .unwrap()
        .check(&c)
        .unwrap_err();
    assert!(e.to_string().contains("car 99 does not exist"), "{e}");
    assert!(
        crate::config::grammar::fault("tcu:2@1")
            .unwrap()
            .check(&c)
            .is_ok()
    );
}

#[test]
fn every_role_receives_only_what_the_dbc_says_its_node_receives() {
    use crate::config::Params;
    use crate::wire::MessageDef;
    let p = Params {
        consist: Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap(),
        ..Default::default()
    };
    let cfg = NodeConfig::new(std::sync::Arc::new(p.model().unwrap()), 0.01, 300.0);
    let plan = Plan {
        roles: RoleSet::ALL,
        units: None,
        scenario: Scenario::emergency(60.0),
        faults: Vec::new(),
        train: Default::default(),
    };
    let roles = plan.build(&cfg).unwrap();
    assert_eq!(roles.len(), 1 + 1 + 8 + 16 + 1);
    let mut total = 0;
    for r in &roles {
        let node = r.id().dbc_node();
        for id in r.rx_ids() {
            let m = MessageDef::by_id(id).unwrap();
            assert!(
                m.receivers.contains(&node),
                "{} receives {} but the DBC lists {:?}",
                r.id(),
                m.name,
                m.receivers
            );
            total += usize::from(!crate::node::canopen::cob::is_service(id));
        }
    }
    // A TCU hears its unit's command, the motion, NMT and its SDO requests: not the 100-odd
    // IDs of a 24-car bus.
    let tcu = roles.iter().find(|r| r.id() == RoleId::Tcu(2)).unwrap();
    assert_eq!(tcu.rx_ids().len(), 4);
    assert!(total < 120, "{total} PDOs");
    // The CCU hears every other node's heartbeat (the boot-ups, for the NMT master) and EMCY.
    let ccu = roles.iter().find(|r| r.id() == RoleId::Ccu).unwrap();
    let services = ccu
        .rx_ids()
        .into_iter()
        .filter(|&i| crate::node::canopen::cob::is_service(i));
    assert_eq!(services.count(), 2 + 2 * (roles.len() - 1));
}
