use super::*;
use crate::wire::e2e::Counts;

fn ev<'a>(counts: &'a Counts, stopped: bool) -> Evidence<'a> {
    Evidence {
        stopped,
        stop_distance_m: 500.0,
        stop_time_s: 30.0,
        e2e: counts,
        events: &[],
        first_fault_s: None,
        frames: &[],
    }
}

fn one(check: Check, e: &Evidence) -> Verdict {
    let x = Expectation {
        name: "x".into(),
        check,
    };
    judge(&[x], e).remove(0)
}

#[test]
fn nothing_to_measure_is_a_failure_that_says_so() {
    let c = Counts::default();
    let e = ev(&c, true);
    for (check, says) in [
        (
            Check::EbLatched {
                after: Moment::Named("fault".into()),
                within_ms: 100.0,
            },
            "no fault was planned",
        ),
        (
            Check::EbLatched {
                after: Moment::Named("driver_silent".into()),
                within_ms: 100.0,
            },
            "no DriverCommand",
        ),
        (
            Check::Signal {
                signal: "BrakeCommand.Level".into(),
                equals: Some(SignalValue::Name("EB".into())),
                min: None,
                max: None,
                from_s: 0.0,
                to_s: None,
            },
            "no frame",
        ),
        (
            Check::Reaches(Reach {
                signal: "CarBrakeStatus_01.CylinderPressure".into(),
                at_least: Some(100.0),
                at_most: None,
                after: Moment::At(1.0),
                within_ms: 10.0,
            }),
            "no frame",
        ),
    ] {
        let v = one(check, &e);
        assert!(!v.pass && v.measured.contains(says), "{v:?}");
    }
    let v = one(
        Check::StopDistance {
            min_m: 0.0,
            max_m: 1e6,
        },
        &ev(&c, false),
    );
    assert!(!v.pass && v.measured.contains("no standstill"), "{v:?}");
    let v = one(
        Check::StopDistance {
            min_m: 499.0,
            max_m: 501.0,
        },
        &e,
    );
    assert!(v.pass, "{v:?}");
}

#[test]
fn counts_are_held_to_their_class() {
    let c = Counts {
        ok: 10,
        timed_out: 2,
        ..Counts::default()
    };
    let e = ev(&c, true);
    let check = |class: &str, max| Check::E2e {
        class: class.into(),
        max,
    };
    assert!(one(check("crc_or_data_id", 0), &e).pass);
    assert!(!one(check("timed_out", 1), &e).pass);
    assert!(!one(check("any", 1), &e).pass);
    assert!(one(check("any", 2), &e).pass);
}
