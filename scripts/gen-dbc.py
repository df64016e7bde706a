#!/usr/bin/env python3
"""Writes dbc/emu_brake.dbc, the one source of truth for the wire.

The DBC is long because every unit, car and node instance has its own frame (base ID + index,
so that candump filters and arbitration work per instance); writing 356 near-identical BO_
blocks by hand would invite typos. This script is only an authoring aid: the committed DBC is
what the codec is generated from and what cantools reads. Run it after editing the tables below:

    scripts/gen-dbc.py > dbc/emu_brake.dbc
"""

MAX_UNITS, MAX_CARS = 16, 32
LEVELS = [(0, "REL")] + [(n, f"{n}N") for n in range(1, 8)] + [(8, "EB")]

# (signal, start, length, signed, factor, offset, min, max, unit, comment, values)
CRC = ("E2E_CRC", 0, 8, False, 1, 0, 0, 255, "", "AUTOSAR E2E Profile 1 CRC-8 (0x1D) over Data ID and bytes 1..n", None)
CTR = ("E2E_Counter", 8, 4, False, 1, 0, 0, 14, "", "AUTOSAR E2E Profile 1 alive counter, 0..14", None)

# The SecOC trailer (issue 29) of every message a node sends, in the last 8 bytes of its CAN FD
# frame: the freshness value's low 16 bits and a 48-bit AES-128-CMAC (docs/wire.md#authentication).
# DriverCommand, the rig's desk, stays a classic frame that canplayer replays as it is; the
# node's own desk sends DriverCommandAuth, the same signals authenticated.
def secoc(data_len):
    """The FD length that holds `data_len` bytes and the trailer, and the trailer's signals."""
    fd_len = 12 if data_len <= 4 else 16
    at = (fd_len - 8) * 8
    return fd_len, [
        ("SecOC_Freshness", at, 16, False, 1, 0, 0, 65535, "",
         "SecOC freshness value: the sender's tick, low 16 bits", None),
        ("SecOC_MAC", at + 16, 48, False, 1, 0, 0, 281474976710655, "",
         "SecOC authenticator: AES-128-CMAC over Data ID, session, tick and payload, truncated to 48 bits", None)]

# The desk's signals: the rig's DriverCommand and the node's own DriverCommandAuth share them.
DESK = [CRC, CTR,
        ("BrakeHandle", 12, 4, False, 1, 0, 0, 8, "", "Brake handle position", LEVELS),
        ("EmergencyLoop", 16, 1, False, 1, 0, 0, 1, "", "Emergency loop, energised to release: 0 = open (brake)",
         [(0, "OPEN"), (1, "CLOSED")])]

# name, base id, instances, dlc, transmitter, receivers, cycle: ("tick", n) or ("fixed", ms), e2e, comment, signals
MESSAGES = [
    ("DriverCommand", 0x201, 1, 3, "DriverDesk", "CCU", ("fixed", 20), True,
     "Driver desk brake handle and emergency loop, the CCU's RPDO1 (0x200 + node 1). The frame a HIL rig "
     "replays with canplayer.",
     DESK),
    ("DriverCommandAuth", 0x183, 1, 3, "DriverDesk", "CCU", ("fixed", 20), True,
     "The node's own driver desk (node 3), its TPDO1: DriverCommand's signals, authenticated. Once the CCU has heard it, it takes "
     "no unauthenticated DriverCommand.",
     DESK),
    ("BrakeCommand", 0x181, 1, 3, "CCU", "EBCU,Vehicle", ("tick", 1), True,
     "Train-level brake command from the CCU (node 1, TPDO1) to every EBCU, every tick.",
     [CRC, CTR,
      ("Level", 12, 4, False, 1, 0, 0, 8, "", "Brake level in force", LEVELS),
      ("EbLatched", 16, 1, False, 1, 0, 0, 1, "", "Emergency brake latched until standstill and release",
       [(0, "NO"), (1, "YES")]),
      ("Mode", 17, 2, False, 1, 0, 0, 3, "", "Train-level mode",
       [(0, "NORMAL"), (1, "DEGRADED"), (2, "EMERGENCY"), (3, "SAFE")])]),
    ("UnitBrakeCommand", 0x190, MAX_UNITS, 8, "EBCU", "TCU,Vehicle", ("tick", 1), True,
     "Unit-level command from unit UU's EBCU (node 15 + UU, TPDO1), every tick: the electric brake request to each of its motor cars "
     "(eqns 7-8 give every motor car of a unit the same share) and the brake cylinder pressure command of "
     "each of its cars (eqn 10), car 1 = the unit's first car.",
     [CRC, CTR,
      ("ElectricRequest", 12, 12, False, 0.1, 0, 0, 409.5, "kN", "Electric brake force requested from each motor car of the unit", None),
      ("PressureCar1", 24, 10, False, 1, 0, 0, 1023, "kPa", "Brake cylinder pressure command, unit car 1", None),
      ("PressureCar2", 34, 10, False, 1, 0, 0, 1023, "kPa", "Brake cylinder pressure command, unit car 2", None),
      ("PressureCar3", 44, 10, False, 1, 0, 0, 1023, "kPa", "Brake cylinder pressure command, unit car 3", None),
      ("PressureCar4", 54, 10, False, 1, 0, 0, 1023, "kPa", "Brake cylinder pressure command, unit car 4", None)]),
    ("VehicleMotion", 0x182, 1, 8, "Vehicle", "CCU,EBCU,TCU,DriverDesk", ("tick", 1), True,
     "Train motion from the vehicle (node 2, TPDO1; the HIL stand-in for the train), every tick.",
     [CRC, CTR,
      ("Speed", 12, 16, False, 0.01, 0, 0, 655.35, "km/h", "Train speed", None),
      ("Distance", 28, 20, False, 0.1, 0, 0, 104857.5, "m", "Distance since the brake application", None),
      ("Deceleration", 48, 12, True, 0.001, 0, -2.048, 2.047, "m/s^2", "Total deceleration a' (positive slows)", None),
      ("Standstill", 60, 1, False, 1, 0, 0, 1, "", "Train at rest", [(0, "MOVING"), (1, "STANDSTILL")])]),
    ("ElectricBrakeFeedback", 0x1A0, MAX_CARS, 5, "TCU", "EBCU,Vehicle", ("tick", 1), True,
     "Electric brake feedback from the traction converter of car NN (node 31 + NN, TPDO1), every tick.",
     [CRC, CTR,
      ("ForceAchieved", 12, 12, False, 0.1, 0, 0, 409.5, "kN", "Electric brake force achieved", None),
      ("Capacity", 24, 12, False, 0.1, 0, 0, 409.5, "kN", "Electric brake force available now", None),
      ("State", 36, 2, False, 1, 0, 0, 3, "", "Converter state",
       [(0, "OK"), (1, "DERATED"), (2, "FAULT"), (3, "OFF")])]),
    ("RailAdhesion", 0x680, MAX_UNITS, 8, "Vehicle", "EBCU", ("tick", 10), True,
     "The rail under unit UU's cars, from the vehicle (the HIL stand-in for wheels and rail; its TPDO 4 + UU, "
     "COB-ID 0x67F + UU), every 10 ticks, "
     "only while the run models adhesion: each car's adhesion limit mu*m*g*s and whether its wheels slid in the "
     "last cycle; car 1 = the unit's first car. Its EBCU blends within the limits (README, Adhesion).",
     [CRC, CTR] + [(f"LimitCar{n}", 12 + 11 * (n - 1), 11, False, 0.2, 0, 0, 409.4, "kN",
                    f"Adhesion limit of unit car {n}", None) for n in range(1, 5)] +
     [("Slides", 56, 4, False, 1, 0, 0, 15, "", "Bit n-1 set: unit car n slid in the last cycle", None)]),
    ("CarBrakeStatus", 0x690, MAX_CARS, 5, "EBCU", "Vector__XXX", ("tick", 10), False,
     "Per-car brake status of car NN for inspection (not acted on; its unit's EBCU's TPDO 4 + the car's place in "
     "the unit, COB-ID 0x68F + NN), every 10 ticks.",
     [("ElectricForce", 0, 12, False, 0.1, 0, 0, 409.5, "kN", "Electric brake force FEB", None),
      ("PneumaticForce", 12, 12, False, 0.1, 0, 0, 409.5, "kN", "Pneumatic brake force FAB", None),
      ("CylinderPressure", 24, 10, False, 1, 0, 0, 1023, "kPa", "Brake cylinder pressure pBC", None),
      ("Unit", 34, 4, False, 1, 1, 1, 16, "", "Unit the car belongs to", None),
      ("Slide", 38, 1, False, 1, 0, 0, 1, "", "WSP active: the car's brake force is held at its adhesion limit",
       [(0, "NO"), (1, "YES")])]),
]

NODE_IDS = [("CCU", 0x01), ("Vehicle", 0x02), ("Desk", 0x03)] + \
    [(f"EBCU{u:02d}", 0x10 + u - 1) for u in range(1, MAX_UNITS + 1)] + \
    [(f"TCU{n:02d}", 0x20 + n - 1) for n in range(1, MAX_CARS + 1)]
NODE_STATUS = [CRC, CTR,
               ("State", 12, 3, False, 1, 0, 0, 4, "", "Node state",
                [(0, "BOOT"), (1, "OPERATIONAL"), (2, "DEGRADED"), (3, "SAFE_STATE"), (4, "FAULT")]),
               ("FaultBits", 16, 16, False, 1, 0, 0, 65535, "",
                "bit0 command lost, bit1 feedback lost, bit2 request lost, bit3 motion lost, bit4 E2E errors, "
                "bit5 tick overrun, bit6 bus error, bit7 node missing", None)]


# CiA 301's services (the predefined connection set), event-driven: no cycle, no E2E, no
# SecOC (CiA 301 has none, and python-canopen must reach every node).
NMT = [("Command", 0, 8, False, 1, 0, 0, 255, "", "NMT command specifier",
        [(1, "START"), (2, "STOP"), (128, "ENTER_PRE_OPERATIONAL"), (129, "RESET_NODE"),
         (130, "RESET_COMMUNICATION")]),
       ("NodeId", 8, 8, False, 1, 0, 0, 127, "", "The node addressed; 0: every node", None)]
SYNC = [("Counter", 0, 8, False, 1, 0, 0, 240, "", "SYNC counter, 1..overflow (0x1019); the tick index", None)]
EMCY = [("ErrorCode", 0, 16, False, 1, 0, 0, 65535, "", "Emergency error code (0: error reset)", None),
        ("ErrorRegister", 16, 8, False, 1, 0, 0, 255, "", "The error register (0x1001)", None),
        ("ManufacturerError", 24, 40, False, 1, 0, 0, 1099511627775, "", "Manufacturer-specific error field", None)]
SDO = [("Command", 0, 8, False, 1, 0, 0, 255, "", "SDO command specifier", None),
       ("Index", 8, 16, False, 1, 0, 0, 65535, "", "Object index (initiate and abort frames; "
        "a segment carries data in bytes 1-7)", None),
       ("SubIndex", 24, 8, False, 1, 0, 0, 255, "", "Object sub-index (initiate and abort frames)", None),
       ("Data", 32, 32, False, 1, 0, 0, 4294967295, "", "Expedited data, or the abort code", None)]

# CiA 301's NMT states as a heartbeat carries them.
HEARTBEAT = [("NmtState", 0, 7, False, 1, 0, 0, 127, "", "NMT state of the node",
              [(0, "BOOT_UP"), (4, "STOPPED"), (5, "OPERATIONAL"), (127, "PRE_OPERATIONAL")])]


def fmt(x):
    return repr(float(x)).rstrip("0").rstrip(".") if isinstance(x, float) else str(x)


def main():
    out = ['VERSION ""', "", "NS_ :", "\tCM_", "\tBA_DEF_", "\tBA_", "\tVAL_", "\tBA_DEF_DEF_", "",
           "BS_:", "", "BU_: DriverDesk CCU EBCU TCU Vehicle Rig", ""]
    frames = []  # (id, name, dlc, tx, rx, cycle, e2e, comment, signals)
    for name, base, n, dlc, tx, rx, cycle, e2e, comment, sigs in MESSAGES:
        for i in range(1, n + 1):
            fname = name if n == 1 else f"{name}_{i:02d}"
            c = comment.replace("UU", f"{i:02d}").replace("NN", f"{i:02d}")
            length, auth = (dlc, []) if name == "DriverCommand" else secoc(dlc)
            frames.append((base + i - 1, fname, length, tx, rx, cycle, e2e, c, sigs + auth))
    frames.append((0x000, "NMT", 2, "CCU", "CCU,EBCU,TCU,Vehicle,DriverDesk", ("fixed", 0), False,
                   "CiA 301 NMT command from the NMT master (the CCU, or a rig's) to one node or all.", NMT))
    frames.append((0x080, "SYNC", 1, "CCU", "CCU,EBCU,TCU,Vehicle,DriverDesk", ("fixed", 0), False,
                   "CiA 301 SYNC from the SYNC producer (the CCU, or a rig's master): with --tick-source "
                   "sync, each SYNC is a tick.", SYNC))
    for node, nid in NODE_IDS:
        role = "DriverDesk" if node == "Desk" else "".join(ch for ch in node if ch.isalpha())
        frames.append((0x080 + nid, f"EMCY_{node}", 8, role, "CCU", ("fixed", 0), False,
                       f"CiA 301 emergency object of node {node} (COB-ID 0x80 + {nid}).", EMCY))
        frames.append((0x580 + nid, f"SdoTx_{node}", 8, role, "Rig", ("fixed", 0), False,
                       f"CiA 301 SDO, server to client: node {node}'s responses (COB-ID 0x580 + {nid}).", SDO))
        frames.append((0x600 + nid, f"SdoRx_{node}", 8, "Rig", "CCU,EBCU,TCU,Vehicle,DriverDesk",
                       ("fixed", 0), False,
                       f"CiA 301 SDO, client to server: requests to node {node} (COB-ID 0x600 + {nid}).", SDO))
    for node, nid in NODE_IDS:
        role = "DriverDesk" if node == "Desk" else "".join(ch for ch in node if ch.isalpha())
        length, auth = secoc(4)
        # The desk's state is its commands: it has a heartbeat and no NodeStatus.
        if node != "Desk":
            frames.append((0x480 + nid, f"NodeStatus_{node}", length, role, "CCU", ("fixed", 100), True,
                           f"Status of node {node} (node-ID {nid}), its TPDO4 (0x480 + node-ID), every 100 ms: "
                           "the node's state beyond its NMT state, which its heartbeat carries.",
                           NODE_STATUS + auth))
        frames.append((0x700 + nid, f"Heartbeat_{node}", 1, role, "CCU", ("fixed", 100), False,
                       f"CiA 301 heartbeat of node {node} (node-ID {nid}, COB-ID 0x700 + node-ID): its NMT state, "
                       "every producer heartbeat time (0x1017, 100 ms by default); 0 is the boot-up message.",
                       HEARTBEAT))
    frames.sort()
    for fid, fname, dlc, tx, rx, _, _, _, sigs in frames:
        out.append(f"BO_ {fid} {fname}: {dlc} {tx}")
        for s, start, length, signed, factor, offset, lo, hi, unit, _, _ in sigs:
            sign = "-" if signed else "+"
            out.append(f' SG_ {s} : {start}|{length}@1{sign} ({fmt(factor)},{fmt(offset)}) '
                       f'[{fmt(lo)}|{fmt(hi)}] "{unit}" {rx}')
        out.append("")
    out.append("")
    for fid, fname, *_rest in frames:
        comment = _rest[5]
        out.append(f'CM_ BO_ {fid} "{comment}";')
        for s, *_x in _rest[6]:
            out.append(f'CM_ SG_ {fid} {s} "{_x[8]}";')
    out += ['BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;',
            'BA_DEF_ BO_ "GenMsgStartDelayTime" INT 0 65535;',
            'BA_DEF_ BO_ "EmuTickMultiple" INT 0 100;',
            'BA_DEF_ BO_ "EmuE2EDataId" INT 0 65535;',
            'BA_DEF_ BO_ "VFrameFormat" ENUM "StandardCAN","ExtendedCAN","reserved","reserved","reserved",'
            '"reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
            '"reserved","StandardCAN_FD","ExtendedCAN_FD";',
            'BA_DEF_ "BusType" STRING;',
            'BA_DEF_ BO_ "GenMsgSendType" ENUM "Cyclic","Event";',
            'BA_DEF_DEF_ "GenMsgCycleTime" 0;',
            'BA_DEF_DEF_ "GenMsgStartDelayTime" 0;',
            'BA_DEF_DEF_ "EmuTickMultiple" 0;',
            'BA_DEF_DEF_ "EmuE2EDataId" 0;',
            'BA_DEF_DEF_ "VFrameFormat" "StandardCAN";',
            'BA_DEF_DEF_ "BusType" "CAN FD";',
            'BA_DEF_DEF_ "GenMsgSendType" "Cyclic";',
            'BA_ "BusType" "CAN FD";']
    for fid, fname, dlc, tx, rx, cycle, e2e, *_ in frames:
        kind, n = cycle
        ms = n * 10 if kind == "tick" else n
        if ms:
            out.append(f'BA_ "GenMsgCycleTime" BO_ {fid} {ms};')
        else:
            out.append(f'BA_ "GenMsgSendType" BO_ {fid} 1;')
        # A message slower than the tick starts (ID mod its cycle in ticks) ticks late, so that
        # the slow messages spread over the ticks of their cycle instead of all coming in one
        # (real ECUs are not in phase, and one crowded tick set the node's worst wake).
        cycle_ticks = max(ms // 10, 1)
        # The desks, the rig's and the node's own, send at the start of the cycle.
        if cycle_ticks > 1 and fid % cycle_ticks and fname not in ("DriverCommand", "DriverCommandAuth"):
            out.append(f'BA_ "GenMsgStartDelayTime" BO_ {fid} {fid % cycle_ticks * 10};')
        if kind == "tick":
            out.append(f'BA_ "EmuTickMultiple" BO_ {fid} {n};')
        if e2e:
            out.append(f'BA_ "EmuE2EDataId" BO_ {fid} {0x1000 + fid};')
        if dlc > 8:
            out.append(f'BA_ "VFrameFormat" BO_ {fid} 14;')
    for fid, fname, *_rest in frames:
        for s, *_x in _rest[6]:
            vals = _x[9]
            if vals:
                out.append(f"VAL_ {fid} {s} " + " ".join(f'{v} "{t}"' for v, t in vals) + " ;")
    print("\n".join(out))


if __name__ == "__main__":
    main()
