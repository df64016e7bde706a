//! Issue 29: `forged_acted` is the virtual bus's ledger (its tap) of who sent what against what
//! the receivers acted on. An injected frame of a sender that runs in this process is a
//! forgery if it is acted on; an injected frame of a sender that does not (the rig's desk
//! replayed) is the rig's input. The figure can say "not zero", and says so in the text.

mod common;

use common::{json, ok_stdout, safety_events};

#[test]
fn a_desk_log_that_is_the_only_desk_is_input_not_forgery() {
    let root = env!("CARGO_MANIFEST_DIR");
    let log = format!("{root}/scripts/scenario-4n-7n-eb.log");
    let toml = format!("{root}/scripts/scenario-4n-7n-eb.toml");
    let base = ["run", "--preset", "paper-tm-mmt", "--v0", "120", "--json"];
    let replayed = json(
        &[
            &base[..],
            &["--roles", "ccu,ebcu,tcu,vehicle", "--inject", &log],
        ]
        .concat(),
    );
    let own = json(&[&base[..], &["--scenario", &toml]].concat());
    assert_eq!(replayed["stopped"], true, "{replayed}");
    assert!(replayed["injected"]["sent"].as_u64().unwrap() > 500);
    assert_eq!(replayed["forged_acted"], 0, "{}", replayed["roles"]);
    let (a, b) = (
        own["stop_distance_m"].as_f64().unwrap(),
        replayed["stop_distance_m"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 0.01 * a, "own desk {a} m, the log {b} m");
}

#[test]
fn a_copy_acted_on_where_its_sender_is_silent_is_counted_and_said() {
    // A capture under a session given on purpose, played into a run of the same session
    // whose CCU falls silent at 3 s: from then on the copies of its BrakeCommand carry
    // freshness values nobody has used, pass every check, and steer the EBCUs. That is what
    // the MAC cannot catch (the key and the session are the same), and the ledger must.
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("cap.log");
    let cap = cap.to_str().unwrap();
    let base = ["run", "--v0", "100", "--session", "5EC0C"];
    json(&[&base[..], &["--candump", cap, "--json"]].concat());
    // An injected log plays from its first frame: a frame of no one at t = 0 keeps the
    // capture's times, so that each copy comes in its original's tick.
    let text = std::fs::read_to_string(cap).unwrap();
    std::fs::write(cap, format!("(0.000000) vcan0 7F0#00\n{text}")).unwrap();
    let replay = [&base[..], &["--fault", "ccu@3s", "--inject", cap]].concat();
    let j = json(&[&replay[..], &["--json"]].concat());
    let forged = j["forged_acted"].as_u64().unwrap();
    assert!(forged > 100, "{forged}: {}", j["roles"]);
    let ebcu = j["roles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "EBCU01")
        .unwrap();
    assert!(ebcu["forged_acted"].as_u64().unwrap() > 100, "{ebcu}");
    // The copies stand in for the silent CCU: no EBCU loses its command.
    let lost: Vec<String> = safety_events(&j)
        .into_iter()
        .filter(|e| e.contains("command_lost"))
        .collect();
    assert!(lost.is_empty(), "{lost:?}");
    let text = ok_stdout(&replay);
    assert!(
        text.contains(&format!("FORGED FRAMES ACTED ON: {forged}")),
        "{text}"
    );
}
