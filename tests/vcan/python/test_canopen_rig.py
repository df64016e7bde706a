"""Issue 30: python-canopen 2.4.1 as the rig's NMT master and SDO client, on a real vcan0.

The vcan suite runs this (tests/vcan/canopen.rs): in the icount guest, or directly on a host
with CAN. The node runs every role, its own desk among them, with `--nmt rig`: its nodes wait in
pre-operational for this master. The steps run in file order on
one node process:

1. every node's boot-up is seen, then its heartbeat says pre-operational;
2. each node's EDS, written by `emu-brake eds`, loads with `canopen.import_od`, and the SDO
   client reads each node's identity and name through it;
3. the producer heartbeat time (0x1017) is written in pre-operational and takes effect; the
   desk's receive timeout (0x3000.2) is refused out of range (0x06090031, 0x06090032), then
   written, and its RPDO's deadline (0x1400.5) follows;
4. NMT start: every heartbeat says operational; the same writes are now refused with 0x08000022;
5. a live value (the vehicle's 0x2000.3, VehicleMotion's Speed) uploaded by SDO is the raw
   value of the last VehicleMotion PDO before the response; every node's PDO communication and
   mapping objects, uploaded by SDO, are its EDS's, and decode its PDOs;
6. the TCU fault of the run (`--fault tcu:3@…`) arrives as an EMCY (0x5000) from node 34;
7. at standstill, NMT stop moves every heartbeat to stopped, and NMT reset brings every boot-up
   again, then pre-operational;
8. a second node process ticks on the rig's SYNC alone (`network.sync.start(0.01)`): its 7N stop
   from 120 km/h is simulate's within 0.5 %.
"""

import json
import os
import subprocess
import threading
import time

import can
import canopen
import pytest

BIN = os.environ["EMU_BRAKE_BIN"]
IFACE = os.environ.get("EMU_BRAKE_VCAN", "vcan0")
OUT = os.environ.get("EMU_BRAKE_VCAN_OUT", "/tmp")
# paper-tm-mmt, TM+MMT: its CCU, vehicle, desk, two EBCUs and three motor cars' TCUs.
NODES = {1: "CCU", 2: "vehicle", 3: "driver", 16: "EBCU01", 17: "EBCU02", 33: "TCU02", 34: "TCU03",
         35: "TCU04"}
VEHICLE_MOTION, VEHICLE_SDO_TX = 0x182, 0x582


class Recorder(can.Listener):
    """Every frame on the bus, in the order the notifier hands them over."""

    def __init__(self):
        self.frames = []
        self.lock = threading.Lock()

    def on_message_received(self, m):
        with self.lock:
            self.frames.append((m.timestamp, m.arbitration_id, bytes(m.data)))

    def snapshot(self):
        with self.lock:
            return list(self.frames)


def wait_for(what, cond, timeout=30.0):
    end = time.time() + timeout
    while time.time() < end:
        if cond():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    eds = tmp_path_factory.mktemp("eds")
    subprocess.run([BIN, "eds", "--preset", "paper-tm-mmt", "--out-dir", str(eds)], check=True)
    net = canopen.Network()
    net.connect(interface="socketcan", channel=IFACE, fd=True)
    rec = Recorder()
    net.notifier.add_listener(rec)
    nodes = {n: net.add_node(n, str(eds / f"{name}.eds")) for n, name in NODES.items()}
    report = open(os.path.join(OUT, "canopen-rig.json"), "w")
    errors = open(os.path.join(OUT, "canopen-rig.err"), "w")
    proc = subprocess.Popen(
        [BIN, "run", "--bus", IFACE, "--nmt", "rig",
         "--preset", "paper-tm-mmt", "--v0", "30", "--level", "7N", "--hold", "60",
         "--fault", "tcu:3@4s", "--candump", os.path.join(OUT, "canopen-rig.log"), "--json"],
        stdout=report, stderr=errors)
    time.sleep(0.5)
    assert proc.poll() is None, open(errors.name).read()
    yield net, nodes, rec, proc
    if proc.poll() is None:
        proc.terminate()
    proc.wait(timeout=30)
    report.close()
    errors.close()
    net.disconnect()


def heartbeats(rec, node, since=0):
    return [d for (_, i, d) in rec.snapshot()[since:] if i == 0x700 + node]


def wait_states(nodes, state, timeout=10.0):
    for n, node in nodes.items():
        wait_for(f"node {n} {state}", lambda: node.nmt.state == state, timeout)


def test_1_every_node_boots_up_into_pre_operational(rig):
    _, nodes, rec, _ = rig
    for n in NODES:
        wait_for(f"node {n}'s boot-up", lambda: b"\x00" in heartbeats(rec, n))
    wait_states(nodes, "PRE-OPERATIONAL")
    # No PDO leaves a node that no master started.
    pdos = [i for (_, i, _) in rec.snapshot() if 0x180 < i < 0x580 or 0x680 <= i < 0x700]
    assert pdos == [], [hex(i) for i in pdos[:5]]


def test_2_the_sdo_client_reads_identity_and_name_through_each_eds(rig):
    _, nodes, _, _ = rig
    for n, node in nodes.items():
        assert node.sdo["Identity object"]["Serial number"].raw == n
        assert node.sdo[0x1018][1].raw == 0
        # 15 bytes and more: a segmented upload.
        assert node.sdo["Manufacturer device name"].raw == f"emu-brake {NODES[n]}"


def test_3_a_parameter_writes_in_pre_operational_and_takes_effect(rig):
    _, nodes, rec, _ = rig
    tcu = nodes[33]
    tcu.sdo[0x1017].raw = 50
    assert tcu.sdo[0x1017].raw == 50
    start = len(rec.snapshot())
    wait_for("10 heartbeats of node 33", lambda: len(heartbeats(rec, 33, start)) >= 10)
    times = [t for (t, i, _) in rec.snapshot()[start:] if i == 0x700 + 33]
    gaps = [b - a for a, b in zip(times[1:], times[2:])]
    assert all(0.03 < g < 0.07 for g in gaps), gaps
    # The desk's receive timeout (0x3000.2), validated: at most the run's --timeout-ticks (3),
    # at least 1. Its RPDO's deadline (0x1400.5) follows: 2 ticks of 10 ms.
    desk = nodes[3]
    assert desk.sdo[0x1400][5].raw == 30
    for bad, code in [(4, 0x06090031), (0, 0x06090032)]:
        with pytest.raises(canopen.SdoAbortedError) as e:
            desk.sdo[0x3000][2].raw = bad
        assert e.value.code == code, hex(e.value.code)
    desk.sdo[0x3000][2].raw = 2
    assert desk.sdo[0x3000][2].raw == 2 and desk.sdo[0x1400][5].raw == 20


def test_4_start_makes_every_node_operational_and_the_parameter_read_only(rig):
    net, nodes, _, _ = rig
    net.nmt.state = "OPERATIONAL"
    wait_states(nodes, "OPERATIONAL")
    for obj, value in [(nodes[33].sdo[0x1017], 100), (nodes[3].sdo[0x3000][2], 3)]:
        with pytest.raises(canopen.SdoAbortedError) as e:
            obj.raw = value
        assert e.value.code == 0x08000022


def test_5_a_live_value_is_the_pdo_as_sent(rig):
    _, nodes, rec, _ = rig
    wait_for("VehicleMotion", lambda: any(i == VEHICLE_MOTION for (_, i, _) in rec.snapshot()))
    before = len(rec.snapshot())
    speed = nodes[2].sdo[0x2000][3].raw
    frames = rec.snapshot()
    at = next(k for k in range(before, len(frames)) if frames[k][1] == VEHICLE_SDO_TX)
    vm = next(d for (_, i, d) in reversed(frames[:at]) if i == VEHICLE_MOTION)
    pdo = (int.from_bytes(vm[:8], "little") >> 12) & 0xFFFF
    assert speed == pdo, (speed, vm.hex())
    assert speed > 500, f"moving: {speed / 100} km/h"


def test_5b_the_pdo_objects_read_by_sdo_are_the_eds_and_decode_the_pdos(rig):
    """Every node's PDO communication and mapping objects (0x1400/0x1600, 0x1800/0x1A00),
    uploaded by SDO, are the EDS's; the vehicle's VehicleMotion, decoded through the mapping
    read by SDO, gives the Speed bits of the frame."""
    net, nodes, _, _ = rig
    for n, node in nodes.items():
        for pdos in (node.tpdo, node.rpdo):
            pdos.read(from_od=True)
            want = {k: (m.cob_id, m.trans_type, m.event_timer, [(v.index, v.subindex, v.length)
                                                               for v in m.map])
                    for k, m in pdos.map.items() if m.cob_id}
            if n == 3 and pdos is node.rpdo:
                # Step 3 wrote the desk's receive timeout: 2 ticks, its RPDO's deadline 20 ms.
                cob, trans, _, mapping = want[1]
                want[1] = (cob, trans, 20, mapping)
            pdos.read()  # by SDO
            got = {k: (m.cob_id, m.trans_type, m.event_timer, [(v.index, v.subindex, v.length)
                                                              for v in m.map])
                   for k, m in pdos.map.items() if m.cob_id}
            assert got == want and got, (n, got, want)
    vm = next(m for m in nodes[2].tpdo.map.values() if m.cob_id == VEHICLE_MOTION)
    assert vm.wait_for_reception(timeout=5.0) is not None
    speed = next(v for v in vm.map if v.index == 0x2000 and v.subindex == 3)
    frame = int.from_bytes(bytes(vm.data)[:8], "little")
    assert speed.raw == (frame >> 12) & 0xFFFF, (speed.raw, bytes(vm.data).hex())


def test_6_the_tcu_fault_arrives_as_an_emcy(rig):
    _, nodes, _, _ = rig
    # The log, not wait(): the fault may come before this step does.
    log = nodes[34].emcy.log
    wait_for("TCU03's EMCY", lambda: any(e.code == 0x5000 for e in log), timeout=30)
    assert all(e.register & 0x01 for e in log if e.code == 0x5000)


def test_7_at_standstill_stop_and_reset_move_every_heartbeat(rig):
    net, nodes, rec, _ = rig
    standstill = lambda: any(i == VEHICLE_MOTION and (d[7] >> 4) & 1 for (_, i, d) in rec.snapshot())
    wait_for("standstill", standstill, timeout=60)
    net.nmt.state = "STOPPED"
    wait_states(nodes, "STOPPED")
    start = len(rec.snapshot())
    net.nmt.state = "RESET"
    for n in NODES:
        wait_for(f"node {n}'s boot-up after the reset", lambda: b"\x00" in heartbeats(rec, n, start))
    wait_states(nodes, "PRE-OPERATIONAL")


def test_8_the_rigs_sync_drives_a_stop_as_simulate_has_it(rig):
    """The rig's `network.sync.start(0.01)` is the only clock: the node's own timers are off
    (`--tick-source sync --sync rig`). A 7N stop from 120 km/h stops within 0.5 % of simulate."""
    net, _, _, proc = rig
    proc.terminate()
    proc.wait(timeout=30)
    args = ["--preset", "paper-tm-mmt", "--v0", "120", "--level", "7N"]
    sim = json.loads(subprocess.run([BIN, "simulate", *args, "--json"], capture_output=True,
                                    text=True, check=True).stdout)
    with open(os.path.join(OUT, "canopen-sync.err"), "w") as errors:
        node = subprocess.Popen(
            [BIN, "run", "--bus", IFACE, "--tick-source", "sync", "--sync", "rig", "--nmt", "self",
             *args, "--hold", "0.2", "--t-max", "120", "--json",
             "--candump", os.path.join(OUT, "canopen-sync.log")],
            stdout=subprocess.PIPE, stderr=errors, text=True)
        time.sleep(1.0)
        assert node.poll() is None, open(errors.name).read()
        net.sync.start(0.01)
        try:
            out, _ = node.communicate(timeout=300)
        finally:
            net.sync.stop()
    with open(os.path.join(OUT, "canopen-sync.json"), "w") as f:
        f.write(out)
    j = json.loads(out)
    assert j["stopped"], out
    d, s = j["stop_distance_m"], sim["stop_distance_m"]
    assert abs(d - s) / s < 0.005, (d, s)
