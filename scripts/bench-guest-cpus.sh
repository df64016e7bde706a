#!/usr/bin/env bash
# A report, not a test: the node's work per tick in the icount guest (`EMU_BRAKE_VM_BENCH=1
# scripts/vm-test.sh`) on two CPU models, `max` (AES-NI, as a rig's CPU has) and `qemu64` (no
# AES instructions: the MAC in software), for three trains, this build beside OLD (an earlier
# build, e.g. the last one before authentication) in the same guest.
# Usage: OLD=path/to/an/earlier/emu-brake [OLD_NAME="its commit"] scripts/bench-guest-cpus.sh
# Writes docs/bench/guest-cpus.md under a header of the date, the host and the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-page.sh
[ -x "${OLD:-}" ] || { echo "bench-guest-cpus: OLD=path to an earlier emu-brake build is needed" >&2; exit 2; }
report=target/bench/guest-cpus.md
mkdir -p target/bench
{
  echo "# The node's work per tick in the icount guest, by CPU model"
  echo
  echo "One vCPU under \`-icount shift=0,sleep=off,align=off\` (1 ns an instruction), vcan0, a 10 ms"
  echo "tick; \`new\` is this commit's build, \`old\` is ${OLD_NAME:-an earlier build}, run one after the other in"
  echo "the same guest; the CPU is busybox \`time\`'s user + sys. Trains: paper-tm-mmt EB from"
  echo "120 km/h, validation-4m4t 7N from 100 km/h, TMM+MMT ×4 (24 cars) EB from 120 km/h."
  for cpu in max qemu64; do
    echo
    echo "## \`-cpu $cpu\`"
    echo
    EMU_BRAKE_VM_CPU=$cpu EMU_BRAKE_VM_BENCH=1 EMU_BRAKE_VM_VARIANTS="new:" EMU_BRAKE_VM_OLD="$OLD" \
      scripts/vm-test.sh 2>/dev/null | grep '^|'
  done
} > "$report"
cat "$report"
bench_page guest-cpus "the icount guest by CPU model" "$report" \
  "[What authentication costs](../performance.md#what-authentication-costs-issue-29)"
