use super::*;
use proptest::prelude::*;

const T_KG: u32 = 43_200_000;

/// Unit `node` (slot node − 15, its cars from `first`) boots, describes itself as `kind` and
/// its motor cars' TCUs are heard, in that order.
fn placed(node: u8, kind: &str, first: usize) -> Vec<News> {
    let kinds: Vec<CarKind> = Consist::parse(kind)
        .map(|c| c.kinds().to_vec())
        .unwrap_or_default();
    let mut mass_g = [0; MAX_CARS_PER_UNIT];
    for m in mass_g.iter_mut().take(kind.len().min(MAX_CARS_PER_UNIT)) {
        *m = T_KG;
    }
    let mut v = vec![
        News::Booted { node },
        News::Described {
            node,
            unit: Described {
                kind: kind.into(),
                first_car: first,
                mass_g,
            },
        },
    ];
    for (i, k) in kinds.iter().enumerate() {
        if *k == CarKind::Motor {
            v.push(News::Tcu {
                node: (TCU_BASE + first + i) as u8,
                alive: true,
            });
        }
    }
    v
}

/// A unit whose cars follow the slots before it, 3 a slot.
fn unit(node: u8, kind: &str) -> Vec<News> {
    let slot = usize::from(node) - 15;
    placed(node, kind, 3 * (slot - 1) + 1)
}

/// Feeds `heard` one a tick, then ticks until something is decided (or 50 ticks pass).
fn settle(i: &mut Inauguration, heard: Vec<News>, standing: bool) -> Decision {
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
        Decision::Formed(f) => f
            .consist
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
        assert_eq!(
            i.formed().map(|f| f.consist.code()),
            Some(vec![0, 1, 1, 1, 0])
        );
    }
}

#[test]
fn nothing_forms_before_every_unit_is_described_and_the_bus_settles() {
    let mut i = Inauguration::new(5);
    i.heard(News::Booted { node: 16 }, true);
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
    let mut dup = unit(16, "TM");
    dup.extend(placed(16, "MMT", 1).into_iter().skip(1));
    let mut answered_twice = unit(16, "TM");
    answered_twice.push(News::Twice { node: 16 });
    let seventeen: Vec<News> = (16..33).flat_map(|n| unit(n, "T")).collect();
    let too_many_cars: Vec<News> = (16..25).flat_map(|n| unit(n, "TTTT")).collect();
    let no_tcu = unit(16, "TM")[..2].to_vec();
    let mut massless = unit(16, "TM");
    if let Some(News::Described { unit, .. }) = massless.get_mut(1) {
        unit.mass_g[1] = 0;
    }
    let overlap = [unit(16, "TMM"), placed(17, "MT", 3)].concat();
    let cases: Vec<(Vec<News>, &str)> = vec![
        (dup, "two units answer as node 16"),
        (answered_twice, "two units answer as node 16"),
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
            placed(16, "TTT", 31),
            "node 16 describes itself as `TTT`: unit in slot 1: its 3 cars from car slot 31 pass",
        ),
        (massless, "`TM`: car 2 has no mass"),
        (
            no_tcu,
            "node 16: car 2 is a motor car and its TCU (node 33) was not heard",
        ),
        (overlap, "units in slots 1 and 2 both claim car slot 3"),
    ];
    for (heard, want) in cases {
        let mut i = Inauguration::new(3);
        match settle(&mut i, heard, true) {
            Decision::Refused(r) => assert!(r.to_string().contains(want), "{r} / {want}"),
            other => panic!("{want}: {other:?}"),
        }
        assert!(i.formed().is_none(), "{want}: no train");
    }
}

#[test]
fn a_unit_coupled_or_uncoupled_at_standstill_reforms_the_train_and_in_motion_is_a_fault() {
    let mut i = Inauguration::new(3);
    settle(&mut i, [unit(16, "TM"), unit(17, "MMT")].concat(), true);
    let d = settle(&mut i, unit(18, "TMM"), true);
    assert_eq!(formed(&d), "TM+MMT+TMM");
    let d = settle(&mut i, vec![News::Silent { node: 17 }], true);
    assert_eq!(formed(&d), "TM+TMM");
    // In motion: a fault, and the train stays what it was.
    i.heard(News::Silent { node: 18 }, false);
    assert_eq!(i.tick(), Decision::ChangedInMotion { node: 18 });
    i.heard(News::Booted { node: 19 }, false);
    assert_eq!(i.tick(), Decision::ChangedInMotion { node: 19 });
    for _ in 0..10 {
        assert_eq!(i.tick(), Decision::Same);
    }
    assert_eq!(
        i.formed().map(|f| f.consist.code()),
        Some(vec![0, 1, 0, 1, 1])
    );
    // A TCU that falls silent at standstill leaves a motor car without its TCU: refused.
    let d = settle(
        &mut i,
        vec![News::Tcu {
            node: 39,
            alive: false,
        }],
        true,
    );
    assert!(
        matches!(d, Decision::Refused(Refusal::TcuMissing { .. })),
        "{d:?}"
    );
    // Every unit gone at standstill: no train, said once.
    let gone = [16, 18].map(|node| News::Silent { node }).to_vec();
    assert_eq!(
        settle(&mut i, gone, true),
        Decision::Refused(Refusal::NoUnits)
    );
    assert!(i.formed().is_none());
    assert_eq!(i.tick(), Decision::Same);
}

proptest! {
    /// R1's 8 cars in 4 units, their messages in any order: the same consist every time.
    #[test]
    fn any_boot_order_forms_the_same_train(order in Just((0..16usize).collect::<Vec<_>>()).prop_shuffle()) {
        let units = [unit(16, "TM"), unit(17, "MT"), unit(18, "TM"), unit(19, "MT")];
        let all = units.concat();
        // A unit's own messages keep their order (boot, description, TCUs); units interleave.
        let mut per: Vec<std::collections::VecDeque<News>> =
            units.into_iter().map(Into::into).collect();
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
