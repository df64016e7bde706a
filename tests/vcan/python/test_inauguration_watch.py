"""Issue 31: python-canopen 2.4.1 watches the CCU form the train on a real vcan0.

The vcan suite runs this (tests/vcan/inauguration.rs). The CCU and the vehicle start alone
(`run --consist auto`), then the two units of paper-tm-mmt, each a process of its own. The rig
hears the CCU start each node of the train by its own NMT command (none broadcast, none before
the train formed), and reads back over SDO what the CCU read and wrote: each unit's
self-description (0x2200) and the train directory it wrote into the vehicle (0x2210, 0x2211).
"""

import json
import os
import struct
import subprocess
import threading
import time

import can
import canopen

BIN = os.environ["EMU_BRAKE_BIN"]
IFACE = os.environ.get("EMU_BRAKE_VCAN", "vcan0")
TRAIN_NODES = [2, 3, 16, 17, 33, 34, 35]


class Recorder(can.Listener):
    def __init__(self):
        self.frames = []
        self.lock = threading.Lock()

    def on_message_received(self, m):
        with self.lock:
            self.frames.append((m.timestamp, m.arbitration_id, bytes(m.data)))

    def snapshot(self):
        with self.lock:
            return list(self.frames)


def auto(*args):
    return subprocess.Popen([BIN, "run", "--bus", IFACE, "--consist", "auto", "--json", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)


def test_python_canopen_watches_the_ccu_form_the_train_and_reads_it_back():
    net = canopen.Network()
    net.connect(interface="socketcan", channel=IFACE, fd=True)
    rec = Recorder()
    net.notifier.add_listener(rec)
    train = auto("--roles", "driver,ccu,vehicle", "--level", "EB", "--v0", "120")
    time.sleep(0.3)
    units = [auto("--roles", "ebcu,tcu", "--unit", u, "--level", "EB", "--v0", "120")
             for u in ("MMT@2:3", "TM@1:1")]
    try:
        end = time.time() + 30
        operational = lambda: any(i == 0x702 and d == b"\x05" for (_, i, d) in rec.snapshot())
        while time.time() < end and not operational():
            time.sleep(0.05)
        assert operational(), "the vehicle never became operational"
        frames = rec.snapshot()
        starts = [d for (_, i, d) in frames if i == 0 and d[:1] == b"\x01"]
        assert sorted(d[1] for d in starts) == sorted(TRAIN_NODES), starts
        # No node was started before the CCU had read both units and written the vehicle.
        first_start = next(t for (t, i, d) in frames if i == 0 and d[:1] == b"\x01")
        writes = [t for (t, i, d) in frames if i == 0x602 and d[1:4] == b"\x10\x22\x00"]
        assert writes and max(writes) < first_start
        od = canopen.ObjectDictionary()
        ebcu = {n: net.add_node(canopen.RemoteNode(n, od)) for n in (16, 17)}
        assert ebcu[16].sdo.upload(0x2200, 1) == b"TM"
        assert ebcu[17].sdo.upload(0x2200, 1) == b"MMT"
        assert ebcu[17].sdo.upload(0x2200, 2) == b"\x03"
        vehicle = net.add_node(canopen.RemoteNode(2, od))
        assert vehicle.sdo.upload(0x2210, 0) == b"\x02"
        tm, mmt = (struct.unpack("<I", vehicle.sdo.upload(0x2210, s))[0] for s in (1, 2))
        # slot | first car << 8 | cars << 16 | U_i << 24 (car k is bit k, 1 a motor car).
        assert (tm, mmt) == (0x02020101, 0x03030302), (hex(tm), hex(mmt))
        masses = [struct.unpack("<I", vehicle.sdo.upload(0x2211, s))[0] for s in range(1, 6)]
        # TM's two cars, then MMT's three: each unit's 0x2200:3 onwards.
        mass = lambda n, s: struct.unpack("<I", ebcu[n].sdo.upload(0x2200, s))[0]
        described = [mass(16, 3), mass(16, 4), mass(17, 3), mass(17, 4), mass(17, 5)]
        assert masses == described, (masses, described)
        out, _ = train.communicate(timeout=120)
        report = json.loads(out)
        formed = [e for r in report["roles"] for e in r["events"] if e["cause"] == "train_formed"]
        assert [e["consist"] for e in formed] == ["TM+MMT"], formed
        assert report["stopped"]
    finally:
        for p in [train, *units]:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)
        net.disconnect()
