use super::*;
use proptest::prelude::*;

/// Unit `node` boots, describes itself as `kind` and its motor cars' TCUs are heard, in that
/// order.
fn unit(node: u8, kind: &str) -> Vec<Heard> {
    let mut v = vec![
        Heard::Booted { node },
        Heard::Described {
            node,
            kind: kind.into(),
            serial: 1000 + u32::from(node),
        },
    ];
    // A description that is not a unit has no TCUs to hear.
    let kinds = Consist::parse(kind)
        .map(|c| c.kinds().to_vec())
        .unwrap_or_default();
    for (i, k) in kinds.iter().enumerate() {
        if *k == CarKind::Motor {
            v.push(Heard::Tcu { node, car: i + 1 });
        }
    }
    v
}

/// Feeds `heard` one a tick, then ticks until something is decided (or 50 ticks pass).
fn settle(i: &mut Inauguration, heard: Vec<Heard>, standing: bool) -> Decision {
    let mut last = Decision::Same;
    for h in heard {
        i.heard(h, standing);
        match i.tick() {
            Decision::Same => {}
            d => last = d,
        }
    }
    for _ in 0..50 {
        match i.tick() {
            Decision::Same => {}
            d => return d,
        }
    }
    last
}

fn formed(d: &Decision) -> String {
    match d {
        Decision::Formed(c) => c
            .units()
            .iter()
            .map(|u| u.kinds.iter().map(|k| k.letter()).collect::<String>())
            .collect::<Vec<_>>()
            .join("+"),
        other => format!("{other:?}"),
    }
}

#[test]
fn two_units_form_tm_mmt_in_node_id_order_whichever_boots_first() {
    for first_mmt in [false, true] {
        let (a, b) = (unit(16, "TM"), unit(17, "MMT"));
        let heard = if first_mmt {
            [b, a].concat()
        } else {
            [a, b].concat()
        };
        let mut i = Inauguration::new(5);
        assert_eq!(formed(&settle(&mut i, heard, true)), "TM+MMT");
        assert_eq!(i.consist().map(|c| c.code()), Some(vec![0, 1, 1, 1, 0]));
    }
}

#[test]
fn nothing_forms_before_every_unit_is_described_and_the_bus_settles() {
    let mut i = Inauguration::new(5);
    i.heard(Heard::Booted { node: 16 }, true);
    for _ in 0..20 {
        assert_eq!(i.tick(), Decision::Same, "undescribed");
    }
    for h in unit(16, "TM") {
        i.heard(h, true);
    }
    // The tick that sees the change, then 4 quiet ones; the 5th quiet tick forms.
    for _ in 0..5 {
        assert_eq!(i.tick(), Decision::Same, "settling");
    }
    assert_eq!(formed(&i.tick()), "TM");
    assert_eq!(i.tick(), Decision::Same, "said once");
}

#[test]
fn each_refusal_names_its_cause_and_forms_no_train() {
    let dup = vec![
        Heard::Described {
            node: 16,
            kind: "TM".into(),
            serial: 1,
        },
        Heard::Described {
            node: 16,
            kind: "MMT".into(),
            serial: 2,
        },
    ];
    let seventeen: Vec<Heard> = (16..33).flat_map(|n| unit(n, "T")).collect();
    let too_many_cars: Vec<Heard> = (16..25).flat_map(|n| unit(n, "TTTT")).collect();
    let no_tcu = vec![Heard::Described {
        node: 16,
        kind: "TM".into(),
        serial: 1,
    }];
    let cases: Vec<(Vec<Heard>, &str)> = vec![
        (dup, "two units answer as node 16"),
        (seventeen, "17 units: a train has at most 16"),
        (too_many_cars, "36 cars: a train has at most 32"),
        (
            unit(16, "TMTMT")[..2].to_vec(),
            "node 16 describes itself as `TMTMT`",
        ),
        (
            unit(16, "TX")[..2].to_vec(),
            "node 16 describes itself as `TX`",
        ),
        (
            no_tcu,
            "node 16: car 2 is a motor car and its TCU was not heard",
        ),
    ];
    for (heard, want) in cases {
        let mut i = Inauguration::new(3);
        match settle(&mut i, heard, true) {
            Decision::Refused(r) => assert!(r.to_string().contains(want), "{r} / {want}"),
            other => panic!("{want}: {other:?}"),
        }
        assert!(i.consist().is_none(), "{want}: no train");
    }
}

#[test]
fn a_unit_coupled_or_uncoupled_at_standstill_reforms_the_train_and_in_motion_is_a_fault() {
    let mut i = Inauguration::new(3);
    settle(&mut i, [unit(16, "TM"), unit(17, "MMT")].concat(), true);
    let d = settle(&mut i, unit(18, "TMM"), true);
    assert_eq!(formed(&d), "TM+MMT+TMM");
    let d = settle(&mut i, vec![Heard::Silent { node: 17 }], true);
    assert_eq!(formed(&d), "TM+TMM");
    // In motion: a fault, and the train stays what it was.
    i.heard(Heard::Silent { node: 18 }, false);
    assert_eq!(i.tick(), Decision::ChangedInMotion { node: 18 });
    i.heard(Heard::Booted { node: 19 }, false);
    assert_eq!(i.tick(), Decision::ChangedInMotion { node: 19 });
    for _ in 0..10 {
        assert_eq!(i.tick(), Decision::Same);
    }
    assert_eq!(i.consist().map(|c| c.code()), Some(vec![0, 1, 0, 1, 1]));
}

proptest! {
    /// R1's 8 cars in 4 units, their messages in any order: the same consist every time.
    #[test]
    fn any_boot_order_forms_the_same_train(order in Just((0..16usize).collect::<Vec<_>>()).prop_shuffle()) {
        let all: Vec<Heard> = [unit(16, "TM"), unit(17, "MT"), unit(18, "TM"), unit(19, "MT")].concat();
        // A unit's own messages keep their order (boot, description, TCUs); units interleave.
        let mut per: Vec<std::collections::VecDeque<Heard>> = (16..20u8)
            .map(|n| all.iter().filter(|h| h.node() == n).cloned().collect())
            .collect();
        let mut heard = Vec::new();
        for k in order.iter().cycle().take(64) {
            if let Some(h) = per.get_mut(k % 4).and_then(|q| q.pop_front()) {
                heard.push(h);
            }
        }
        prop_assert_eq!(heard.len(), all.len());
        let mut i = Inauguration::new(4);
        prop_assert_eq!(formed(&settle(&mut i, heard, true)), "TM+MT+TM+MT");
    }
}
