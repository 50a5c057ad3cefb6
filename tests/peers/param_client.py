#!/usr/bin/env python3
"""A pymavlink ground station that questions `rflysat rig emulate` about parameters and
failure injection, as an independent MAVLink implementation.

It listens on a loopback TCP port (bound once), starts the emulator (`--rflysat BIN`)
connecting to it, and then, in order (each answer awaited with a bounded wait):
  list      PARAM_REQUEST_LIST                         -> every PARAM_VALUE
  read      PARAM_REQUEST_READ SYS_FAILURE_EN by name
  mismatch  PARAM_SET SYS_FAILURE_EN = 1 as REAL32 (its type is INT32), then a read by name
  wrong_id  PARAM_REQUEST_READ by name to system 2, then NO_SUCH_PARAM, then index 1
  set       PARAM_SET SYS_FAILURE_EN = 1 as INT32 (bytewise)
  inject    MAV_CMD_INJECT_FAILURE motor 1 off, GPS off, motor 1 ok
  set0      PARAM_SET SYS_FAILURE_EN = 0, then motor 1 off again
Messages are answered in order, so "the first PARAM_VALUE after a request" tells whether an
earlier message was answered. What it received is printed as one JSON object.
"""

import argparse
import json
import os
import socket
import struct
import subprocess
import sys
import time

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mav  # noqa: E402

WAIT_S = 20.0  # generous: the machine is shared


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rflysat", required=True)
    args = ap.parse_args()

    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    srv.settimeout(WAIT_S)
    port = srv.getsockname()[1]
    emu = subprocess.Popen(
        [args.rflysat, "rig", "emulate", "--connect", f"tcp:127.0.0.1:{port}",
         "--timeout-s", "30", "--flights", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        conn, _ = srv.accept()
        report = session(conn)
        conn.close()
        out, err = emu.communicate(timeout=WAIT_S)
        report["emulator_exit"] = emu.returncode
        report["emulator_stderr"] = err.decode(errors="replace")
    finally:
        if emu.poll() is None:
            emu.kill()
            emu.wait()
    print(json.dumps(report))


class Link:
    def __init__(self, sock):
        self.sock = sock
        self.sock.settimeout(0.2)
        self.m = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self.m.robust_parsing = True
        self.inbox = []

    def send(self, msg):
        self.sock.sendall(msg.pack(self.m))

    def wait(self, pred):
        """The first message satisfying pred (others are kept in order, not dropped)."""
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            for i, msg in enumerate(self.inbox):
                if pred(msg):
                    return self.inbox.pop(i)
            try:
                data = self.sock.recv(4096)
            except socket.timeout:
                continue
            if not data:
                return None
            for msg in self.m.parse_buffer(data) or []:
                self.inbox.append(msg)
        return None

    def drop(self, kind):
        self.inbox = [x for x in self.inbox if x.get_type() != kind]


def value(msg):
    if msg is None:
        return None
    v = msg.param_value
    if msg.param_type == mav.MAV_PARAM_TYPE_INT32:
        v = struct.unpack("<i", struct.pack("<f", v))[0]
    return {"id": msg.param_id, "value": v, "type": msg.param_type,
            "index": msg.param_index, "count": msg.param_count}


def as_int32_float(i):
    return struct.unpack("<f", struct.pack("<i", i))[0]


def session(sock):
    link = Link(sock)
    is_value = lambda x: x.get_type() == "PARAM_VALUE"  # noqa: E731
    hb = link.wait(lambda x: x.get_type() == "HEARTBEAT")
    rep = {"heartbeat": None if hb is None else {
        "system": hb.get_srcSystem(), "component": hb.get_srcComponent(),
        "autopilot": hb.autopilot}}
    sysid, comp = 1, 1

    link.send(mav.MAVLink_param_request_list_message(sysid, comp))
    first = value(link.wait(is_value))
    listed = [first]
    while first is not None and len(listed) < first["count"]:
        listed.append(value(link.wait(is_value)))
    rep["list"] = listed

    link.send(mav.MAVLink_param_request_read_message(sysid, comp, b"SYS_FAILURE_EN", -1))
    rep["read"] = value(link.wait(is_value))

    link.send(mav.MAVLink_param_set_message(
        sysid, comp, b"SYS_FAILURE_EN", 1.0, mav.MAV_PARAM_TYPE_REAL32))
    link.send(mav.MAVLink_param_request_read_message(sysid, comp, b"SYS_FAILURE_EN", -1))
    rep["mismatch"] = value(link.wait(is_value))

    link.send(mav.MAVLink_param_request_read_message(2, comp, b"SYS_FAILURE_EN", -1))
    link.send(mav.MAVLink_param_request_read_message(sysid, comp, b"NO_SUCH_PARAM", -1))
    link.send(mav.MAVLink_param_request_read_message(sysid, comp, b"", 1))
    rep["wrong_id"] = value(link.wait(is_value))

    link.send(mav.MAVLink_param_set_message(
        sysid, comp, b"SYS_FAILURE_EN", as_int32_float(1), mav.MAV_PARAM_TYPE_INT32))
    rep["set"] = value(link.wait(is_value))

    def inject(unit, kind, instance):
        link.drop("COMMAND_ACK")
        link.send(mav.MAVLink_command_long_message(
            sysid, comp, mav.MAV_CMD_INJECT_FAILURE, 0, unit, kind, instance, 0, 0, 0, 0))
        ack = link.wait(lambda x: x.get_type() == "COMMAND_ACK"
                        and x.command == mav.MAV_CMD_INJECT_FAILURE)
        return None if ack is None else ack.result

    rep["inject"] = {"motor_off": inject(101, 1, 1), "gps_off": inject(4, 1, 0),
                     "motor_ok": inject(101, 0, 1)}

    link.send(mav.MAVLink_param_set_message(
        sysid, comp, b"SYS_FAILURE_EN", as_int32_float(0), mav.MAV_PARAM_TYPE_INT32))
    rep["set0"] = value(link.wait(is_value))
    rep["inject_disabled"] = inject(101, 1, 1)
    return rep


if __name__ == "__main__":
    sys.exit(main())
