//! The simulator's behaviour, through the real binary.

mod common;
use common::*;

/// Column index of `name`.
fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn fig4_behaviour_paper_tm_mmt_eb_from_300() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("fig4.csv");
    let out = ok_stdout(&paper_eb("300", &["--csv", csv.to_str().unwrap()]));
    assert!(out.contains("stopped"), "{out}");
    let (h, rows) = read_csv(&csv);
    assert_eq!(
        &h[..9],
        &[
            "t_s",
            "v_kmh",
            "x_m",
            "a_ref_mps2",
            "a_mps2",
            "a_total_mps2",
            "car1_feb_kn",
            "car1_fab_kn",
            "car1_pbc_kpa"
        ]
    );
    assert_eq!(h.len(), 6 + 3 * 5);
    let (t, v) = (col(&h, "t_s"), col(&h, "v_kmh"));
    let feb = |n: usize| col(&h, &format!("car{n}_feb_kn"));
    let fab = |n: usize| col(&h, &format!("car{n}_fab_kn"));
    let pbc = |n: usize| col(&h, &format!("car{n}_pbc_kpa"));
    let spring = 878.19 / 0.03 / 1000.0;

    let mut settled_rows = 0;
    for r in &rows {
        // Trailers never brake electrically.
        assert_eq!(r[feb(1)], 0.0);
        assert_eq!(r[feb(5)], 0.0);
        // Cars 3 and 4 share their unit's electric brake equally.
        assert!((r[feb(3)] - r[feb(4)]).abs() < 1e-9);
        // Only the dead time, when neither brakes yet, is excluded.
        if r[v] > 8.0 && r[feb(3)] > 0.0 {
            assert!(
                r[feb(2)] > r[feb(3)],
                "car 2 {} vs car 3 {} at {} km/h",
                r[feb(2)],
                r[feb(3)],
                r[v]
            );
        }
        if r[v] > 8.0 && r[t] > 3.0 {
            settled_rows += 1;
            for n in 2..=5 {
                assert_eq!(r[fab(n)], 0.0, "car {n} air at {} km/h", r[v]);
                assert!((r[pbc(n)] - spring).abs() < 1e-9);
                assert!((r[pbc(n)] - 29.273).abs() < 5e-4);
            }
            assert!(r[fab(1)] > 0.0);
            assert!(r[pbc(1)] > spring);
        }
    }
    assert!(
        settled_rows > 1000,
        "only {settled_rows} settled rows above 8 km/h"
    );

    // Below the changeover every car's pneumatic force rises above what it had at 8 km/h.
    let at8 = rows.iter().find(|r| r[v] <= 8.0).unwrap();
    let last = rows.last().unwrap();
    assert_eq!(last[v], 0.0);
    for n in 1..=5 {
        assert!(
            last[fab(n)] > at8[fab(n)],
            "car {n}: {} then {}",
            at8[fab(n)],
            last[fab(n)]
        );
    }
    // And at standstill the electric brake has faded out entirely.
    for n in 1..=5 {
        assert_eq!(last[feb(n)], 0.0);
    }
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn closed_form_equivalent_response_time() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        &dir,
        "closed.toml",
        r#"
[response]
tau_s = 0.3
t1_s = 0.5
t2_s = 0.7
[resistance]
a_kn = 0.0
b_kn_per_kmh = 0.0
c_kn_per_kmh2 = 0.0
[curves]
EB = [[0.0, 1.0]]
"#,
    );
    let j = json(&[
        "simulate", "--config", &cfg, "--level", "EB", "--v0", "200.3", "--dt", "0.001", "--json",
    ]);
    let v0 = 200.3 / 3.6;
    let expect = v0 * (0.3 + 0.5 + 0.7) + v0 * v0 / 2.0;
    let got = j["stop_distance_m"].as_f64().unwrap();
    let rel = (got - expect).abs() / expect;
    assert!(
        rel < 1e-3,
        "step {got} m vs closed form {expect} m ({:.4} %)",
        rel * 100.0
    );
}

#[test]
fn convergence_10ms_against_1ms() {
    for level in ["EB", "7N", "3N"] {
        let d = |dt: &str| {
            json(&[
                "simulate",
                "--preset",
                "paper-tm-mmt",
                "--level",
                level,
                "--dt",
                dt,
                "--json",
            ])["stop_distance_m"]
                .as_f64()
                .unwrap()
        };
        let (coarse, fine) = (d("0.01"), d("0.001"));
        assert!(
            ((coarse - fine) / fine).abs() < 1e-3,
            "{level}: {coarse} vs {fine}"
        );
    }
}

#[test]
fn json_summary_has_the_documented_fields() {
    let j = json(&[
        "simulate", "--preset", "r3", "--level", "7N", "--v0", "250", "--json",
    ]);
    for k in [
        "stop_distance_m",
        "stop_time_s",
        "consist",
        "level",
        "v0_kmh",
        "dt_s",
        "mean_decel_mps2",
        "stopped",
    ] {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    assert_eq!(j["consist"], "TMM+M+M+MMT");
    assert_eq!(j["level"], "7N");
    assert_eq!(j["v0_kmh"], 250.0);
    assert_eq!(j["stopped"], true);
    assert_eq!(j["cars"].as_array().unwrap().len(), 8);
}

#[test]
fn validate_reproduces_table_3_within_one_percent() {
    let j = json(&["validate", "--json"]);
    let rows = j.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        let e = r["error_pct"].as_f64().unwrap();
        // The paper's own simulation is within 1 % of Table 3; the identified preset must be too
        // (measured +0.00 %, +0.00 %, +0.60 %).
        assert!(e.abs() < 1.0, "{r}");
        let (sim, test) = (r["sim_m"].as_f64().unwrap(), r["test_m"].as_f64().unwrap());
        assert!(((sim - test) / test * 100.0 - e).abs() < 1e-9);
    }
    let text = ok_stdout(&["validate"]);
    assert!(text.contains("1526.8") && text.contains("827.4"), "{text}");
}

#[test]
fn resolved_config_reloads_to_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let resolved = ok_stdout(&["config", "--preset", "r8", "--level", "5N", "--v0", "180"]);
    assert!(
        resolved.contains("[curves]") && resolved.contains("\n5N = "),
        "{resolved}"
    );
    let cfg = write(&dir, "resolved.toml", &resolved);
    let a = json(&[
        "simulate", "--preset", "r8", "--level", "5N", "--v0", "180", "--json",
    ]);
    let b = json(&["simulate", "--config", &cfg, "--json"]);
    assert_eq!(a["stop_distance_m"], b["stop_distance_m"]);
    assert_eq!(a["cars"], b["cars"]);
    // And it is a fixed point.
    assert_eq!(ok_stdout(&["config", "--config", &cfg]), resolved);
    // The JSON form loads back to the same run too.
    let as_json = ok_stdout(&["config", "--config", &cfg, "--json"]);
    let jcfg = write(&dir, "resolved.json", &as_json);
    let c = json(&["simulate", "--config", &jcfg, "--json"]);
    assert_eq!(a["stop_distance_m"], c["stop_distance_m"]);
    let bad = write(&dir, "bad.json", "{\"consist\": \"TM\", \"nope\": 1}");
    let o = run(&["simulate", "--config", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown field `nope`"));
}

#[test]
fn time_limit_is_reported_not_hidden() {
    let dir = tempfile::tempdir().unwrap();
    // Downhill 20 ‰ beats a 1N brake: the train never stops.
    let cfg = write(
        &dir,
        "downhill.toml",
        "[resistance]\ngradient_permille = -20.0\n",
    );
    let j = json(&[
        "simulate", "--config", &cfg, "--level", "1N", "--v0", "100", "--t-max", "60", "--json",
    ]);
    assert_eq!(j["stopped"], false);
    let text = ok_stdout(&[
        "simulate", "--config", &cfg, "--level", "1N", "--v0", "100", "--t-max", "60",
    ]);
    assert!(text.contains("NOT STOPPED"), "{text}");
}

#[test]
fn presets_are_listed() {
    let out = ok_stdout(&["presets"]);
    for name in ["paper-tm-mmt", "validation-4m4t", "r1", "r8"] {
        assert!(
            out.lines().any(|l| l.starts_with(name)),
            "{name} missing from\n{out}"
        );
    }
}

/// Runs a command that must fail as an input error (exit 2) and mention every `needle`.
fn input_error(args: &[&str], needles: &[&str]) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?} printed to stdout");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_inputs_exit_2_and_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    input_error(
        &["simulate", "--consist", "TM+MXT"],
        &["TM+MXT", "unit 2", "`X`", "T or M"],
    );
    input_error(&["simulate", "--consist", "TM++MT"], &["unit 2 is empty"]);
    input_error(&["simulate", "--consist", "TMMMM"], &["5 cars", "1 to 4"]);
    input_error(
        &["simulate", "--consist", &["MMMM"; 9].join("+")],
        &["36 cars", "at most 32"],
    );
    input_error(&["simulate", "--level", "9N"], &["9N", "brake level"]);
    // An unbounded file is refused at its limit, not read until the kernel kills the process.
    input_error(
        &["simulate", "--config", "/dev/zero"],
        &["/dev/zero", "larger than 4 MiB"],
    );
    input_error(&["simulate", "--v0", "-10"], &["run.v0_kmh", "-10"]);
    let neg = write(&dir, "neg.toml", "[mass]\ntrailer_t = -48.0\n");
    input_error(
        &["simulate", "--config", &neg],
        &["mass.trailer_t", "-48", "above 0"],
    );
    let tau = write(&dir, "tau.toml", "[response]\ntau_s = -0.1\n");
    input_error(&["simulate", "--config", &tau], &["response.tau_s", "-0.1"]);
    let fade = write(
        &dir,
        "fade.toml",
        "[electric]\nfade_start_kmh = 5.0\nfade_end_kmh = 8.0\n",
    );
    input_error(
        &["simulate", "--config", &fade],
        &["electric.fade_end_kmh", "8", "fade_start_kmh"],
    );
    let table = write(
        &dir,
        "table.toml",
        "[curves]\n7N = [[0.0, 1.0], [200.0, 0.9], [150.0, 0.8]]\n",
    );
    input_error(
        &["simulate", "--config", &table],
        &["curves.7N[2][0]", "150"],
    );
    let unknown = write(&dir, "unknown.toml", "[response]\ntau = 0.3\n");
    input_error(
        &["simulate", "--config", &unknown],
        &["unknown field `tau`"],
    );
    let top = write(&dir, "top.toml", "consists = \"TM\"\n");
    input_error(
        &["simulate", "--config", &top],
        &["unknown field `consists`"],
    );
    let badc = write(&dir, "badc.toml", "consist = \"TQ\"\n");
    input_error(&["simulate", "--config", &badc], &["TQ", "`Q`"]);
    input_error(
        &["simulate", "--config", "/nonexistent/params.toml"],
        &["/nonexistent/params.toml", "cannot read"],
    );
    input_error(
        &["simulate", "--preset", "r9"],
        &["unknown preset `r9`", "paper-tm-mmt"],
    );
    input_error(&["simulate", "--no-such-flag"], &["--no-such-flag"]);
}
