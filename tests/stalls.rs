//! A stall on purpose (`--stall`) holds a role's task back, as a host that stalls; the run's
//! end still reaches a task that is held (issue 29's review: the held ticks came from inside the
//! ticker, and a stop waited for the stall's end).

mod common;

use common::json;

#[test]
fn a_run_ends_at_its_time_limit_while_every_task_is_held() {
    // Every role held from 1 s for ten minutes; the run's limit is 3 s.
    let j = json(&["run", "--stall", "all@1s:600000", "--t-max", "3", "--json"]);
    assert_eq!(j["stopped"], false, "{j}");
    for r in j["roles"].as_array().unwrap() {
        // Held from tick 100 to the stop at tick 300 or so, not for the stall's 60 000 ticks.
        let missed = r["missed_ticks"].as_u64().unwrap();
        assert!(
            (150..=260).contains(&missed),
            "{}: {missed} ticks held",
            r["name"]
        );
    }
}
