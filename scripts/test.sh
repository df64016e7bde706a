#!/usr/bin/env bash
# The whole test suite: formatting, lints, and every test under cargo.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bootstrap.sh
export PATH="$HOME/.cargo/bin:$PATH"

# cantools, pinned, in a virtual environment of the project's own (tests/wire.rs uses it).
CANTOOLS_VERSION=45.1.0
venv=.cache/venv
if ! "$venv/bin/python" -c "import cantools, sys; sys.exit(cantools.__version__ != '$CANTOOLS_VERSION')" 2>/dev/null; then
  echo "== python venv with cantools==$CANTOOLS_VERSION"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "cantools==$CANTOOLS_VERSION"
fi
export EMU_BRAKE_PYTHON="$PWD/$venv/bin/python"

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --locked --all-targets -- -D warnings
echo "== cargo test"
cargo test --locked --release
