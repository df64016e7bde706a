//! Issue 30 on a real vcan0: python-canopen 2.4.1 as the rig's NMT master and SDO client
//! (tests/vcan/python/test_canopen_rig.py, a pytest), against the real binary.

use super::*;

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn python_canopen_as_the_rigs_master_boots_starts_reads_and_resets_every_node() {
    pytest("test_canopen_rig.py", "9 passed");
}
