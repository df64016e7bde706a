#!/usr/bin/env bash
# Builds the vcan suite (tests/vcan.rs) in release and prints its executable's path.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --locked --no-run --test vcan --message-format=json 2>/dev/null \
  | python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "vcan":
        print(m["executable"])'
