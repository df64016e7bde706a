#!/usr/bin/env bash
# Creates and raises a vcan interface on a host whose kernel has CAN.
# Usage: scripts/vcan-up.sh [IFACE] [--classic]    (default vcan0, with the CAN FD MTU of 72 that
# the node's authenticated frames need; --classic leaves the classic MTU of 16)
set -euo pipefail
iface=vcan0
fd=1
for a in "$@"; do
  case "$a" in
    --fd) fd=1 ;;
    --classic) fd=0 ;;
    -h|--help) sed -n '2,3p' "$0"; exit 0 ;;
    *) iface=$a ;;
  esac
done
if ip link show "$iface" >/dev/null 2>&1; then
  ip link show "$iface" | grep -q "link/can" || { echo "vcan-up: $iface exists but is not a CAN interface" >&2; exit 1; }
  if [ "$fd" -eq 1 ] && ! ip link show "$iface" | grep -q "mtu 72"; then
    [ "$(id -u)" -eq 0 ] || { echo "vcan-up: $iface has the classic MTU; the node's CAN FD frames need 72 (sudo ip link set $iface down mtu 72 up)" >&2; exit 1; }
    ip link set "$iface" down && ip link set "$iface" mtu 72
  fi
  [ "$(id -u)" -eq 0 ] && ip link set up "$iface"
  echo "vcan-up: $iface is there"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "vcan-up: creating $iface needs root (try: sudo $0 $*)" >&2
  exit 1
fi
if ! modprobe vcan 2>/dev/null && ! grep -qw vcan /proc/modules 2>/dev/null; then
  echo "vcan-up: no vcan module for kernel $(uname -r): this kernel has no SocketCAN (use scripts/vm-test.sh)" >&2
  exit 1
fi
if ! ip link add dev "$iface" type vcan 2>/dev/null; then
  echo "vcan-up: 'ip link add dev $iface type vcan' failed: this kernel cannot make vcan interfaces" >&2
  exit 1
fi
[ "$fd" -eq 1 ] && ip link set "$iface" mtu 72
ip link set up "$iface"
echo "vcan-up: $iface is up$([ "$fd" -eq 1 ] && echo ' (CAN FD, mtu 72)')"
