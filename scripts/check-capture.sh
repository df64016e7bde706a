#!/usr/bin/env bash
# The host's half of the vcan suite: cantools (pinned, from .cache/venv) must decode every frame
# of the node's candump capture with the DBC, and emu-brake decode must find no E2E failure.
# Usage: scripts/check-capture.sh OUTDIR    (the suite's EMU_BRAKE_VCAN_OUT)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/check-capture.sh OUTDIR}
cap="$out/node.log"
[ -s "$cap" ] || { echo "check-capture: no capture at $cap (did the vcan suite run?)" >&2; exit 1; }
py=${EMU_BRAKE_PYTHON:-.cache/venv/bin/python}
frames=$(wc -l < "$cap")
decoded=$("$py" -m cantools decode --single-line dbc/emu_brake.dbc < "$cap")
n=$(printf '%s\n' "$decoded" | grep -c ' :: ' || true)
bad=$(printf '%s\n' "$decoded" | grep -c 'Unknown frame\|::  *$' || true)
if [ "$n" -ne "$frames" ] || [ "$bad" -ne 0 ]; then
  echo "check-capture: cantools decoded $n of $frames frames, $bad unknown" >&2
  exit 1
fi
if target/release/emu-brake decode "$cap" | grep -q 'E2E-FAIL\|UNKNOWN\|MALFORMED'; then
  echo "check-capture: emu-brake decode found E2E failures or unknown frames in $cap" >&2
  exit 1
fi
echo "check-capture: cantools decoded all $frames frames of $cap; every protected frame passes E2E"
