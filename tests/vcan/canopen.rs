//! Issue 30 on a real vcan0: python-canopen 2.4.1 as the rig's NMT master and SDO client
//! (tests/vcan/python/test_canopen_rig.py, a pytest), against the real binary.

use super::*;

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn python_canopen_as_the_rigs_master_boots_starts_reads_and_resets_every_node() {
    let test = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/vcan/python/test_canopen_rig.py"
    );
    let o = Command::new(python("python-canopen and pytest"))
        .args(["-m", "pytest", "-x", "-v", "-p", "no:cacheprovider", test])
        .env("EMU_BRAKE_BIN", env!("CARGO_BIN_EXE_emu-brake"))
        .env("EMU_BRAKE_VCAN", iface())
        .env("EMU_BRAKE_VCAN_OUT", out_dir())
        .output()
        .unwrap_or_else(|e| panic!("cannot start python: {e}"));
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    println!("{out}");
    assert!(o.status.success(), "pytest failed:\n{out}\n{err}");
    assert!(out.contains("9 passed"), "{out}");
}
