"""The node's ASC and BLF captures against python-can 4.6.1's readers and writers.

The same run writes a candump log, an ASC and a BLF (`--candump` three times); python-can must
find in each the same frames (count, IDs, data, timestamps to the µs), and emu-brake must read
what python-can's writers made.
"""

import os
import re

import can
import pytest

os.environ["TZ"] = "UTC"  # python-can writes ASC dates in local time


def frames(reader):
    return [
        (round(m.timestamp * 1e6), m.arbitration_id, m.is_extended_id, m.is_fd, bytes(m.data))
        for m in reader
        if not m.is_error_frame
    ]


@pytest.fixture(scope="module")
def capture(emu_brake, tmp_path_factory):
    d = tmp_path_factory.mktemp("cap")
    paths = {ext: d / f"run.{ext}" for ext in ("log", "asc", "blf")}
    args = ["run", "--preset", "paper-tm-mmt", "--v0", "120", "--level", "7N"]
    for p in paths.values():
        args += ["--candump", p]
    emu_brake(*args)
    return paths


def test_python_can_reads_the_nodes_asc_and_blf_as_its_candump_log(capture):
    ref = frames(can.CanutilsLogReader(capture["log"]))
    assert len(ref) > 20_000
    # ASC times count from the measurement's start (the header's date): absolute, not relative.
    asc = frames(can.ASCReader(capture["asc"], relative_timestamp=False))
    blf = frames(can.BLFReader(capture["blf"]))
    for name, got in (("asc", asc), ("blf", blf)):
        assert len(got) == len(ref), name
        bad = [(a, b) for a, b in zip(ref, got) if a != b]
        assert not bad, f"{name}: {len(bad)} frames differ, first {bad[0]}"


def decoded(emu_brake, path):
    """(µs, ID, extended, FD, data) of every frame `emu-brake decode` prints (an FD frame as
    candump writes it, `ID##F DATA`)."""
    out = emu_brake("decode", path).stdout
    got = []
    for line in out.splitlines():
        m = re.match(r"\((\d+)\.(\d{6})\) \S+ ([0-9A-F]+)#(#[0-9A-F])?([0-9A-F]*)", line)
        if m:
            t = int(m[1]) * 1_000_000 + int(m[2])
            got.append((t, int(m[3], 16), len(m[3]) == 8, m[4] is not None, bytes.fromhex(m[5])))
    return got


def write(writer, path, msgs):
    """`msgs` written to `path` by one of python-can's writers."""
    w = writer(path)
    for m in msgs:
        w.on_message_received(m)
    w.stop()


# A Unix time, as a rig's capture has: python-can's BLF writer counts offsets from its first
# frame but writes the start as zeros before 1990, which loses the first frame's time.
BASE_S = 1_765_000_000


def test_emu_brake_reads_what_python_cans_writers_made(emu_brake, capture, tmp_path):
    msgs = list(can.CanutilsLogReader(capture["log"]))
    for m in msgs:
        m.timestamp += BASE_S
        m.channel = 0
    expect = [(round(m.timestamp * 1e6), m.arbitration_id, m.is_extended_id, m.is_fd, bytes(m.data))
              for m in msgs]
    for ext, writer in (("asc", can.ASCWriter), ("blf", can.BLFWriter)):
        path = tmp_path / f"py.{ext}"
        write(writer, path, msgs)
        got = decoded(emu_brake, path)
        assert len(got) == len(expect), ext
        bad = [(a, b) for a, b in zip(expect, got) if a != b]
        assert not bad, f"{ext}: {len(bad)} frames differ, first {bad[0]}"


def test_remote_and_error_frames_python_can_wrote_are_skipped_or_counted(emu_brake, tmp_path):
    """Issue 28, row 1: a BLF remote frame of 0x181 is no BrakeCommand; ASC and BLF agree."""
    msgs = [
        can.Message(timestamp=BASE_S + 1.0, arbitration_id=0x181, is_extended_id=False,
                    is_remote_frame=True, dlc=3, channel=0),
        can.Message(timestamp=BASE_S + 1.1, arbitration_id=0, is_error_frame=True, channel=0),
        can.Message(timestamp=BASE_S + 1.2, arbitration_id=0x7F0, is_extended_id=False,
                    data=b"\x01", channel=0),
    ]
    for ext, writer in (("asc", can.ASCWriter), ("blf", can.BLFWriter)):
        path = tmp_path / f"kinds.{ext}"
        write(writer, path, msgs)
        out = emu_brake("decode", path).stdout
        assert "BrakeCommand" not in out, f"{ext}: a remote frame decoded as data:\n{out}"
        assert "ERRORFRAME" in out, f"{ext}: the error frame is not shown:\n{out}"
        assert "(1 entry skipped" in out, f"{ext}: the remote frame is not counted:\n{out}"
        assert " 7F0#01" in out, ext
