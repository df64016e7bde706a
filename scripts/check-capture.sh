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
# The scenarios' JUnit reports from vcan0, read with Python's own XML parser.
n=0
for x in "$out"/verdicts-*.xml; do
  [ -f "$x" ] || continue
  "$py" - "$x" <<'PY'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
cases = list(root.iter("testcase"))
failed = [c.get("name") for c in cases if c.find("failure") is not None]
assert cases and not failed, f"{sys.argv[1]}: {len(cases)} cases, failed: {failed}"
print(f"check-capture: {sys.argv[1].rsplit('/', 1)[-1]}: {len(cases)} expectations, all PASS")
PY
  n=$((n + 1))
done
[ "$n" -eq 3 ] || { echo "check-capture: $n JUnit reports from the vcan suite, expected 3" >&2; exit 1; }
