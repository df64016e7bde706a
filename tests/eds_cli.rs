//! Issue 30: `emu-brake eds` writes each node's EDS, and python-canopen 2.4.1 (the rig's
//! CANopen master, from the suite's virtual environment: tests/python/requirements.txt) loads
//! every one with `canopen.import_od`, its identity and name as the node's.

mod common;

use common::{ok_stdout, run};
use std::process::Command;

#[test]
fn every_nodes_eds_loads_in_python_canopen_with_its_identity() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eds");
    let text = ok_stdout(&["eds", "--out-dir", out.to_str().unwrap()]);
    assert_eq!(
        text.lines().count(),
        8,
        "driver, CCU, 2 EBCUs, 3 TCUs, vehicle: {text}"
    );
    let script = r#"
import canopen, glob, sys
for f in sorted(glob.glob(sys.argv[1] + "/*.eds")):
    od = canopen.import_od(f)
    print(f.rsplit("/", 1)[-1], od[0x1018][4].default, od[0x1018][2].default, od[0x1008].default, len(list(od)))
"#;
    let o = Command::new(common::python("canopen"))
        .args(["-c", script, out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = String::from_utf8_lossy(&o.stdout);
    // The 7 common objects (0x3000, the node's parameters, among them; an EBCU's unit, 0x2200,
    // beside them), the 4 dummy types the
    // mappings use, and for each PDO a live object, a communication and a mapping object. TPDOs: the CCU's BrakeCommand and NodeStatus; the
    // vehicle's motion, status and its 2 units' rails; the desk's command; EBCU02's unit
    // command, status and its 3 cars' status; a TCU's feedback and status. RPDOs: what each
    // node's receivers take (the CCU: the motion, both desks' commands, 6 nodes' status).
    for (file, id, product, objects) in [
        ("CCU.eds", 1, 1, 7 + 4 + 3 * (2 + 9)),
        ("vehicle.eds", 2, 2, 7 + 4 + 3 * (4 + 6)),
        ("driver.eds", 3, 3, 7 + 4 + 3 * (1 + 1)),
        ("EBCU02.eds", 17, 4, 7 + 1 + 4 + 3 * (5 + 4)),
        ("TCU04.eds", 35, 5, 7 + 4 + 3 * (2 + 2)),
    ] {
        let name = file.trim_end_matches(".eds");
        let line = format!("{file} {id} {product} emu-brake {name} {objects}");
        assert!(got.lines().any(|l| l == line), "{line} not in:\n{got}");
    }
}

#[test]
fn a_node_that_is_not_the_trains_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = run(&["eds", "--node", "tcu:1", "--out-dir", d]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--node `tcu:1`: TCU01 is not a node of consist TM+MMT"),
        "{err}"
    );
    let o = run(&["eds", "--node", "tcu:2", "--out-dir", d]);
    assert!(o.status.success());
    assert!(dir.path().join("TCU02.eds").exists());
}
