#!/usr/bin/env python3
"""Writes the small seed corpus of the fuzz targets (fuzz/corpus/TARGET/NAME) from text in
this file and from the shipped campaigns, catalogs and frames: run from fuzz/ after changing
it. Binary seeds (ULog, MAVLink) are built here field by field."""
import os
import shutil
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FUZZ = os.path.dirname(HERE)
ROOT = os.path.dirname(FUZZ)
CORPUS = os.path.join(FUZZ, "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def crc_x25(data, extra):
    crc = 0xFFFF
    for b in bytes(data) + bytes([extra]):
        tmp = b ^ (crc & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def mav2(seq, msgid, payload, crc_extra, sysid=1, compid=1):
    # MAVLink 2 trims trailing zero bytes of the payload (at least one byte kept).
    p = payload.rstrip(b"\0") or b"\0"
    hdr = struct.pack("<BBBBBBBHB", 0xFD, len(p), 0, 0, seq, sysid, compid,
                      msgid & 0xFFFF, msgid >> 16)
    crc = crc_x25(hdr[1:] + p, crc_extra)
    return hdr + p + struct.pack("<H", crc)


def mavlink_seeds():
    # HEARTBEAT (id 0, CRC extra 50): custom_mode, type, autopilot, base_mode, status, version.
    hb = struct.pack("<IBBBBB", 0x030000, 2, 12, 0x81 | 0x08, 4, 3)
    # HIL_ACTUATOR_CONTROLS (id 93, CRC extra 47): time, flags, controls[16], mode.
    ctl = struct.pack("<QQ16fB", 12_000, 1, *([0.55] * 4 + [0.0] * 12), 0x80)
    ctl_hitl = struct.pack("<QQ16fB", 16_000, 0b1111_0000, *([0.0] * 4 + [0.7] * 4 + [0.0] * 8), 0x80)
    # COMMAND_ACK (id 77, CRC extra 143): command, result.
    ack = struct.pack("<HB", 400, 0)
    # STATUSTEXT (id 253, CRC extra 83): severity, text[50].
    txt = struct.pack("<B50s", 6, b"[fuzz] seed text")
    stream = (mav2(0, 0, hb, 50) + mav2(1, 93, ctl, 47) + mav2(2, 77, ack, 143)
              + mav2(3, 253, txt, 83) + mav2(4, 93, ctl_hitl, 47))
    put("mavlink_link", "heartbeat-actuators-ack-text", b"\x07" + stream)
    put("mavlink_link", "garbage-between-frames", b"\x00" + b"\xfd\x09junk" + stream + b"\xfe\x01")


def ulog_seed():
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 1000))

    def msg(kind, body):
        out.extend(struct.pack("<HB", len(body), ord(kind)) + body)

    msg("B", bytes(8) + bytes(8) + bytes(24))  # flag bits: no incompat flags
    msg("F", b"vehicle_local_position:uint64_t timestamp;float x;float y;float z;"
             b"float vx;float vy;float vz;")
    msg("F", b"vehicle_status:uint64_t timestamp;uint8_t arming_state;uint8_t nav_state;"
             b"uint8_t[6] _padding0;")
    msg("A", struct.pack("<BH", 0, 0) + b"vehicle_local_position")
    msg("A", struct.pack("<BH", 0, 1) + b"vehicle_status")
    for k in range(20):
        t = 1_000_000 + 100_000 * k
        msg("D", struct.pack("<HQ6f", 0, t, 0.0, 0.0, -0.1 * k, 0.0, 0.0, -1.0))
        if k % 10 == 0:
            msg("D", struct.pack("<HQBB6x", 1, t, 2, 4))
    put("ulog", "tiny-position-status.ulg", bytes(out))
    put("ulog", "truncated.ulg", bytes(out[: len(out) - 7]))


def main():
    if os.path.isdir(CORPUS) and "--keep" not in sys.argv:
        shutil.rmtree(CORPUS)
    for name in ("paper-rt.yaml", "safety-margin.yaml", "rflysimsafe-dataset.yaml"):
        with open(os.path.join(ROOT, "campaigns", name), "rb") as f:
            put("campaign", name, f.read())
    for name, seq in {
        "takeoff-inject": "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.8;1,1,10",
        "velocity-land": "2,1;2,4,1,0,0;1,1,3.5;2,5,0,0,0;2,2",
        "repeated-id": "2,6,123544,123544,5,5,5,5;1,1,1",
    }.items():
        put("legacy_sequence", name, seq)
    catalogs = os.path.join(ROOT, "fault-catalog")
    if os.path.isdir(catalogs):
        for name in sorted(os.listdir(catalogs))[:2]:
            with open(os.path.join(catalogs, name), "rb") as f:
                put("fault_catalog", name, f.read())
    frames = os.path.join(ROOT, "frames")
    if os.path.isdir(frames):
        for name in sorted(n for n in os.listdir(frames) if n.endswith(".yaml"))[:3]:
            with open(os.path.join(frames, name), "rb") as f:
                put("frame_file", name, f.read())
    ulog_seed()
    put("truedata", "three-rows",
        b"0,0,0\n0,0,-1\n0,0,-2\n\xff0,0,0\n0,0,-0.1\n0,0,-0.3\n\xff0,0,0\n0.01,0,0\n0,0.02,0\n"
        b"\xff0\n0.01\n0.02\n")
    mavlink_seeds()
    put("profust_json", "hover", PROFUST)
    put("fmea_csv", "table",
        "component,failure_mode,o,s,d\nMotor,\"weak, 70 %\",3,4,2\r\n"
        "\"IMU\",\"noise \"\"15\"\"\",2,2,5\n\nGPS,off,1,5,1\n")


PROFUST = (
    '{"rate_hz": 10, "start": 0, "end": 10, "fall": {"index": 0, "energy_j": 0}, '
    '"indicators": [{"quantity": "vel", "axis": 1, "weight": 1, "samples": '
    '[[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0.15,0],[0,0.15,0]]}]}'
)
if __name__ == "__main__":
    main()
