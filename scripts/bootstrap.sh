#!/usr/bin/env bash
# Installs what emu-brake needs on a fresh Debian/Ubuntu machine: a C linker, the Rust toolchain
# with rustfmt and clippy, and python3 with venv (for the cantools checks). Safe to run again:
# it installs only what is missing. Needs root (or sudo) only when an apt package is missing.
set -euo pipefail

need_apt=()
command -v cc >/dev/null 2>&1 || need_apt+=(build-essential)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3)
# tmux: the monitor's screen tests (tests/monitor_tui.rs) run it in a detached session.
command -v tmux >/dev/null 2>&1 || need_apt+=(tmux)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_apt+=(python3-venv)
command -v curl >/dev/null 2>&1 || { command -v cargo >/dev/null 2>&1 || need_apt+=(curl ca-certificates); }

if [ ${#need_apt[@]} -gt 0 ]; then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || { echo "bootstrap: need root to apt-get install ${need_apt[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  echo "bootstrap: apt-get install ${need_apt[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1 && [ -x "$HOME/.cargo/bin/cargo" ]; then
  export PATH="$HOME/.cargo/bin:$PATH"
fi
if ! command -v cargo >/dev/null 2>&1; then
  # Debian's own cargo is too old for socketcan 4 (MSRV 1.89): use rustup's stable.
  echo "bootstrap: installing the Rust toolchain with rustup" >&2
  curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal \
    --component rustfmt,clippy
  export PATH="$HOME/.cargo/bin:$PATH"
fi
if command -v rustup >/dev/null 2>&1; then
  for c in rustfmt clippy; do
    rustup component list --installed 2>/dev/null | grep -q "^$c" || rustup component add "$c"
  done
fi
