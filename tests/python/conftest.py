"""Fixtures for the Python-side tests: the real emu-brake binary, as a rig's own tests use it.

scripts/test.sh runs these with the pinned venv (python-can 4.6.1, pytest) and EMU_BRAKE_BIN
set to the release build.
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def emu_brake():
    binary = os.environ.get("EMU_BRAKE_BIN", str(ROOT / "target/release/emu-brake"))
    assert pathlib.Path(binary).exists(), f"no emu-brake binary at {binary} (cargo build --release)"

    def run(*args, check=True):
        p = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"emu-brake {args} exited {p.returncode}: {p.stderr}")
        return p

    return run
