#!/usr/bin/env bash
# The whole test suite: formatting, lints, and every test under cargo.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bootstrap.sh
export PATH="$HOME/.cargo/bin:$PATH"

# cantools, python-can and pytest, pinned (tests/python/requirements.txt), in a virtual
# environment of the project's own (tests/wire.rs uses cantools; tests/python/ the others).
venv=.cache/venv
pins=tests/python/requirements.txt
if ! cmp -s "$pins" "$venv/.pins" 2>/dev/null || ! "$venv/bin/python" -c 'import cantools, can, pytest' 2>/dev/null; then
  echo "== python venv with $(tr '\n' ' ' < "$pins")"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q -r "$pins"
  cp "$pins" "$venv/.pins"
fi
export EMU_BRAKE_PYTHON="$PWD/$venv/bin/python"

echo "== layout: no file over 400 lines, no function over 80"
python3 scripts/check-size.py src build.rs
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --locked --all-targets -- -D warnings
echo "== cargo test"
cargo test --locked --release
echo "== python: python-can 4.6.1 against the node's ASC and BLF; a rig's pytest over JUnit"
EMU_BRAKE_BIN="$PWD/target/release/emu-brake" "$venv/bin/python" -m pytest -q tests/python

# The vcan suite on a real SocketCAN interface: directly where the kernel has CAN and vcan0 is
# there or can be made, otherwise in a QEMU guest. No silent skip: only EMU_BRAKE_SKIP_VCAN=1
# skips it, and says so.
echo "== vcan suite"
if [ "${EMU_BRAKE_SKIP_VCAN:-}" = 1 ]; then
  echo "vcan suite SKIPPED: EMU_BRAKE_SKIP_VCAN=1"
elif python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2>/dev/null \
     && scripts/vcan-up.sh vcan0; then
  out=target/vcan-out
  rm -rf "$out"
  EMU_BRAKE_VCAN=vcan0 EMU_BRAKE_VCAN_OUT="$PWD/$out" \
    cargo test --locked --release --test vcan -- --ignored --test-threads=1 --nocapture
  scripts/check-capture.sh "$out"
else
  echo "this kernel has no usable vcan0: running the vcan suite in a QEMU guest"
  scripts/vm-test.sh
fi

# The soak's short form: a report (the node on the real clock at a 1 ms tick, babblers and bad
# frames); it fails only on a panic, a failed run or a forged frame acted on.
echo "== soak, 60 s (scripts/soak.sh 60 for the hour)"
SOAK_OUT="$PWD/target/soak-ci" scripts/soak.sh 1
