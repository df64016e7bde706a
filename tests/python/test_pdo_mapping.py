"""Issue 30, item 4: every PDO in a documented mapping. A CANopen tool that reads a node's PDO
communication and mapping objects (0x1400/0x1600, 0x1800/0x1A00) decodes the node's PDOs as the
DBC does. Here python-canopen 2.4.1 reads them from each node's EDS (`read(from_od=True)`, the
values the SDO server gives; the vcan suite's rig test reads them by SDO), and decodes every PDO of
a run's capture; cantools decodes the same frames with the DBC. Every mapped value must be the
DBC's raw value, bit for bit, signed ones included."""

import pathlib

import canopen
import cantools
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DB = cantools.database.load_file(str(ROOT / "dbc/emu_brake.dbc"))
NODES = {1: "CCU", 2: "vehicle", 3: "driver", 16: "EBCU01", 17: "EBCU02", 33: "TCU02",
         34: "TCU03", 35: "TCU04"}


def frames(log):
    """(id, data) of each frame of a candump -l log, classic and CAN FD."""
    for line in log.read_text().splitlines():
        _, _, frame = line.split()
        ident, data = frame.split("#", 1)
        if data.startswith("#"):
            data = data[2:]  # CAN FD: `##` and a flags nibble
        yield int(ident, 16), bytes.fromhex(data)


@pytest.fixture(scope="module")
def capture(emu_brake, tmp_path_factory):
    d = tmp_path_factory.mktemp("pdo")
    emu_brake("eds", "--preset", "paper-tm-mmt", "--out-dir", d / "eds")
    log = d / "stop.log"
    emu_brake("run", "--preset", "paper-tm-mmt", "--v0", "30", "--level", "7N",
              "--fault", "tcu:3@1s", "--candump", log)
    return d / "eds", list(frames(log))


def test_each_nodes_mapping_decodes_its_pdos_as_the_dbc(capture):
    eds, log = capture
    net = canopen.Network()  # not connected: frames are handed in from the capture
    maps = {}
    for n, name in NODES.items():
        node = net.add_node(n, str(eds / f"{name}.eds"))
        for pdos in (node.tpdo, node.rpdo):
            pdos.read(from_od=True)
            for m in pdos.map.values():
                if m.enabled and m.cob_id:
                    maps.setdefault(m.cob_id, []).append((name, m))
    # Every PDO of the capture has a producer's mapping, and the mapping is the frame's length.
    pdo_ids = {i for (i, _) in log if i in {m.frame_id for m in DB.messages}
               and not DB.get_message_by_frame_id(i).name.startswith(
                   ("NMT", "SYNC", "EMCY", "Heartbeat", "Sdo"))}
    assert pdo_ids and pdo_ids <= set(maps), sorted(hex(i) for i in pdo_ids - set(maps))
    checked = 0
    for ident, data in log:
        if ident not in pdo_ids:
            continue
        msg = DB.get_message_by_frame_id(ident)
        want = msg.decode(data, decode_choices=False, scaling=False, allow_truncated=True)
        for name, m in maps[ident]:
            assert m.length == 8 * msg.length, (name, msg.name, m.length)
            m.on_message(ident, bytearray(data), 0.0)
            got = {v.od.name.split(" (raw")[0]: v.raw for v in m.map
                   if not v.od.name.startswith("Dummy")}
            for sig, raw in got.items():
                assert raw == want[sig], (name, msg.name, sig, raw, want[sig], data.hex())
            assert set(got) == {s.name for s in msg.signals if not s.name.startswith("SecOC_")}
            checked += 1
    assert checked > 1000, checked
    # A braking run's signed values are all positive: a frame of each signed signal at half its
    # minimum, encoded by cantools, decodes through the mapping to the same negative raw. (Not
    # the minimum itself: python-canopen 2.4.1 sign-extends a bit-mapped value only above
    # 1 << (length - 1), so it reads a 12-bit -2048 as 2048.)
    signed = [(msg, s) for msg in DB.messages for s in msg.signals
              if s.is_signed and msg.frame_id in maps]
    assert signed
    for msg, s in signed:
        values = {g.name: 0 for g in msg.signals}
        values[s.name] = s.minimum / 2
        data = msg.encode(values, strict=False, padding=False)
        data = data + bytes(msg.length - len(data))
        want = msg.decode(data, scaling=False, decode_choices=False)[s.name]
        assert want < 0, (msg.name, s.name, want)
        for name, m in maps[msg.frame_id]:
            m.on_message(msg.frame_id, bytearray(data), 0.0)
            got = next(v.raw for v in m.map if v.od.name.startswith(s.name + " "))
            assert got == want, (name, msg.name, s.name, got, want)
