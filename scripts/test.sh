#!/usr/bin/env bash
# The test tiers (README, "Test tiers"):
#   scripts/test.sh quick   debug build: the unit tests and the fast integration tests
#   scripts/test.sh         the full suite, what CI runs: formatting, the size rule, clippy,
#                           every cargo test, pytest, the Slurm test, the vcan suite and the
#                           60 s soak
#   scripts/test.sh vm      the vcan suite alone (on vcan0, or in the QEMU guest)
#   scripts/test.sh soak    the 60 s soak alone
# In the full suite the vcan suite runs beside clippy, the other tests and the soak (its guest
# is one vCPU, and its clock counts instructions, so a busy host cannot make it late).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bootstrap.sh
export PATH="$HOME/.cargo/bin:$PATH"
tier=${1:-full}
case $tier in quick | full | vm | soak) ;; *) echo "test.sh: tier '$tier': expected quick, vm, soak or nothing (the full suite)" >&2; exit 2 ;; esac
t_start=$(date +%s)
took() { echo "== $1 took $(( $(date +%s) - t_start )) s so far"; }

# cantools, python-can and pytest, pinned (tests/python/requirements.txt), in a virtual
# environment of the project's own (tests/wire.rs uses cantools; tests/python/ the others).
venv() {
  local venv=.cache/venv pins=tests/python/requirements.txt
  if ! cmp -s "$pins" "$venv/.pins" 2>/dev/null || ! "$venv/bin/python" -c 'import cantools, can, pytest' 2>/dev/null; then
    echo "== python venv with $(tr '\n' ' ' < "$pins")"
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q -r "$pins"
    cp "$pins" "$venv/.pins"
  fi
  export EMU_BRAKE_PYTHON="$PWD/$venv/bin/python"
}

# The vcan suite on a real SocketCAN interface: directly where the kernel has CAN and vcan0 is
# there or can be made, otherwise in a QEMU guest. No silent skip: only EMU_BRAKE_SKIP_VCAN=1
# skips it, and says so.
vcan_suite() {
  if [ "${EMU_BRAKE_SKIP_VCAN:-}" = 1 ]; then
    echo "vcan suite SKIPPED: EMU_BRAKE_SKIP_VCAN=1"
  elif python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2>/dev/null \
       && scripts/vcan-up.sh vcan0; then
    local out=target/vcan-out
    rm -rf "$out"
    EMU_BRAKE_VCAN=vcan0 EMU_BRAKE_VCAN_OUT="$PWD/$out" \
      cargo test --locked --release --test vcan -- --ignored --test-threads=1 --nocapture
    scripts/check-capture.sh "$out"
  else
    echo "this kernel has no usable vcan0: running the vcan suite in a QEMU guest"
    scripts/vm-test.sh
  fi
}

# The soak's short form: a report (the node on the real clock at a 1 ms tick, babblers and bad
# frames); it fails only on a panic, a failed run or a forged frame acted on.
soak() {
  echo "== soak, 60 s (scripts/soak.sh 60 for the hour)"
  SOAK_OUT="$PWD/target/soak-ci" SOAK_BUILT=1 scripts/soak.sh 1
}

# The fast integration tests: each binary runs in seconds in a debug build.
QUICK_TESTS=(contract reproductions inputs_cli canopen_cli diff_cli simulate_cli plot_cli sweep_cli layers docs_links architecture adhesion
  properties wire no_alloc)

case $tier in
  quick)
    venv
    echo "== cargo test (debug): unit tests and ${QUICK_TESTS[*]}"
    cargo test --locked --lib --bins $(printf -- '--test %s ' "${QUICK_TESTS[@]}")
    took "quick"
    exit 0 ;;
  vm) venv; vcan_suite; took "vm"; exit 0 ;;
  soak) soak; took "soak"; exit 0 ;;
esac

venv
echo "== layout: no file over 400 lines, no function over 80"
python3 scripts/check-size.py src build.rs
echo "== cargo fmt --check"
cargo fmt --all -- --check
# The vcan suite is the longest step: its binary and the node's are built first, and it starts
# while the rest builds and runs.
echo "== cargo build --release (the binary and the vcan suite)"
cargo build --release --locked -q
EMU_BRAKE_VM_SUITE=$(scripts/vcan-suite-path.sh)
[ -x "$EMU_BRAKE_VM_SUITE" ] || { echo "the vcan suite did not build"; exit 1; }
export EMU_BRAKE_VM_SUITE
took "the build of the binary and the vcan suite"
vm_log=target/vcan-suite.log
echo "== vcan suite, beside the rest (its output: $vm_log, shown at its end)"
# In a session of its own, so that a failure here ends the guest too (its whole group).
export -f vcan_suite
setsid bash -c vcan_suite > "$vm_log" 2>&1 &
vm_pid=$!
trap 'kill -- -"$vm_pid" 2>/dev/null || true' EXIT
echo "== cargo build --release (the tests)"
cargo test --release --locked --no-run -q 2>&1 | grep -v '^ *Executable' || true
took "the build"
# The soak is 60 s of the real clock, mostly waiting: beside clippy and the tests, not after.
soak_log=target/soak.log
( soak > "$soak_log" 2>&1 ) &
soak_pid=$!
echo "== cargo clippy --all-targets -- -D warnings"
# In the release build's folder: its build scripts and proc macros serve clippy too (53 s
# against 75 s in a folder of its own, idle). The soak and the guest's suite are built already
# and take no cargo lock.
cargo clippy --release --locked --all-targets -q -- -D warnings
took "clippy"
echo "== cargo test"
cargo test --locked --release --no-fail-fast
took "cargo test"
echo "== python: python-can 4.6.1 against the node's ASC and BLF; a rig's pytest over JUnit"
EMU_BRAKE_BIN="$PWD/target/release/emu-brake" "$EMU_BRAKE_PYTHON" -m pytest -q tests/python
took "pytest"
echo "== Slurm: a 4-task array and its merge for each kind of study, a lost shard resumed"
EMU_BRAKE="$PWD/target/release/emu-brake" scripts/slurm/test.sh
took "the Slurm test"
echo "== waiting for the soak (its output: $soak_log)"
soak_rc=0
wait "$soak_pid" || soak_rc=$?
cat "$soak_log"
[ "$soak_rc" -eq 0 ] || { echo "the soak failed (exit $soak_rc)"; exit "$soak_rc"; }
took "the soak"
echo "== waiting for the vcan suite"
vm_rc=0
wait "$vm_pid" || vm_rc=$?
trap - EXIT
cat "$vm_log"
[ "$vm_rc" -eq 0 ] || { echo "the vcan suite failed (exit $vm_rc)"; exit "$vm_rc"; }
took "the full suite"
