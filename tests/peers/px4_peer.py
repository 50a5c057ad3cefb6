#!/usr/bin/env python3
"""A pymavlink stand-in for PX4 on the autopilot side of the MAVLink HIL protocol.

rflysat's HIL tests run it as an independent MAVLink implementation: it connects over TCP
(or a serial device / pseudo-terminal), sends HEARTBEATs (autopilot 12 = PX4), asks for
HIL_STATE_QUATERNION, answers every HIL_SENSOR with HIL_ACTUATOR_CONTROLS (time echoed,
lockstep flag or HITL motor mask), acknowledges commands, and writes what it received to a
JSON file for the Rust test to check. `--mode` makes it misbehave on purpose.
"""

import argparse
import errno
import json
import os
import random
import select
import socket
import sys
import time
import tty

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mav  # noqa: E402

PX4 = mav.MAV_AUTOPILOT_PX4
ARMED = mav.MAV_MODE_FLAG_SAFETY_ARMED


def finite(x):
    """JSON has no NaN/Infinity: report non-finite numbers (e.g. NaN params) as null."""
    if isinstance(x, float) and (x != x or x in (float("inf"), float("-inf"))):
        return None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    return x


class Closed(Exception):
    """The other side went away."""


class TcpTransport:
    def __init__(self, hostport, deadline):
        host, port = hostport.rsplit(":", 1)
        while True:
            try:
                self.sock = socket.create_connection((host, int(port)), timeout=1.0)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.setblocking(False)

    def read(self, timeout):
        r, _, _ = select.select([self.sock], [], [], timeout)
        if not r:
            return b""
        try:
            data = self.sock.recv(65536)
        except (ConnectionResetError, BrokenPipeError):
            raise Closed()
        except BlockingIOError:
            return b""
        if not data:
            raise Closed()
        return data

    def write(self, data):
        try:
            self.sock.setblocking(True)
            self.sock.sendall(data)
        except (ConnectionResetError, BrokenPipeError):
            raise Closed()
        finally:
            self.sock.setblocking(False)

    def close(self):
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()


class FdTransport:
    """A pty master (we created the pair) or any raw file descriptor."""

    def __init__(self, fd):
        self.fd = fd

    def read(self, timeout):
        r, _, _ = select.select([self.fd], [], [], timeout)
        if not r:
            return b""
        try:
            data = os.read(self.fd, 65536)
        except OSError as e:
            if e.errno == errno.EIO:  # the slave side is not open (yet / any more)
                time.sleep(min(timeout, 0.01))
                return b""
            raise Closed()
        if not data:
            raise Closed()
        return data

    def write(self, data):
        view = memoryview(data)
        while view:
            _, w, _ = select.select([], [self.fd], [], 1.0)
            if not w:
                raise Closed()
            n = os.write(self.fd, view)
            view = view[n:]

    def close(self):
        os.close(self.fd)


class SerialTransport:
    def __init__(self, device, baud):
        import serial  # pyserial

        self.port = serial.Serial(device, baud, timeout=0)

    def read(self, timeout):
        r, _, _ = select.select([self.port.fileno()], [], [], timeout)
        if not r:
            return b""
        try:
            data = self.port.read(65536)
        except Exception:
            raise Closed()
        if not data:
            raise Closed()  # readable but empty: hung up
        return data

    def write(self, data):
        try:
            self.port.write(data)
        except Exception:
            raise Closed()

    def close(self):
        self.port.close()


class Sink:
    """File-like object pymavlink writes encoded frames into."""

    def __init__(self):
        self.out = bytearray()

    def write(self, b):
        self.out += b


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--tcp", help="connect to HOST:PORT")
    g.add_argument("--serial", help="open this serial device (pyserial)")
    g.add_argument("--pty-link", help="create a pty pair and symlink its slave at this path")
    ap.add_argument("--baud", type=int, default=921600)
    ap.add_argument("--out", required=True, help="JSON report path")
    ap.add_argument("--mode", default="normal",
                    choices=["normal", "stall", "garbage", "disconnect", "slow", "silent"])
    ap.add_argument("--after", type=int, default=50, help="sensors answered before misbehaving")
    ap.add_argument("--slow-ms", type=float, default=20.0)
    ap.add_argument("--garbage-bursts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--hitl", action="store_true", help="flags = motor mask (HITL), not lockstep")
    ap.add_argument("--throttle", type=float, default=0.6)
    ap.add_argument("--armed", action="store_true", help="start armed")
    ap.add_argument("--state-interval-us", type=float, default=5000.0)
    ap.add_argument("--reject", action="append", default=[], help="CMD:RESULT to answer with")
    ap.add_argument("--ignore", action="append", default=[], type=int, help="CMD never acked")
    ap.add_argument("--in-progress", action="append", default=[], type=int,
                    help="CMD answered IN_PROGRESS first, ACCEPTED --in-progress-s later")
    ap.add_argument("--in-progress-s", type=float, default=0.2)
    ap.add_argument("--late-ack", action="append", default=[], type=int,
                    help="CMD acknowledged (ACCEPTED) only once --late-ack-s of wall time AND "
                         "--late-ack-sim-s of simulated time have passed since its first "
                         "transmission; retransmissions meanwhile are not answered")
    ap.add_argument("--late-ack-s", type=float, default=1.5)
    ap.add_argument("--late-ack-sim-s", type=float, default=1.2)
    ap.add_argument("--max-seconds", type=float, default=30.0)
    ap.add_argument("--idle-exit", type=float, default=2.0,
                    help="exit after this long without input once something arrived")
    args = ap.parse_args()

    start = time.monotonic()
    deadline = start + args.max_seconds
    rng = random.Random(args.seed)
    rejects = {int(c): int(r) for c, r in (x.split(":") for x in args.reject)}

    link_fd_extra = None
    if args.tcp:
        link = TcpTransport(args.tcp, deadline)
    elif args.serial:
        link = SerialTransport(args.serial, args.baud)
    else:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line editing before the Rust side configures it
        tty.setraw(master)
        link_fd_extra = slave
        if os.path.lexists(args.pty_link):
            os.unlink(args.pty_link)
        os.symlink(os.ttyname(slave), args.pty_link)
        print(args.pty_link, flush=True)
        link = FdTransport(master)

    sink = Sink()
    m = mav.MAVLink(sink, srcSystem=1, srcComponent=1)
    m.robust_parsing = True

    def send(msg):
        m.send(msg)
        data = bytes(sink.out)
        sink.out.clear()
        link.write(data)

    rep = {
        "mode": args.mode,
        "sensor_time_us": [], "sensor_fields": [], "sensor_ids": [],
        "sensor_first": None, "sensor_last": None,
        "gps_time_us": [], "gps_first": None, "gps_ids": [],
        "state_count": 0, "state_first": None,
        "gcs_heartbeats": 0, "gcs_heartbeat_types": [],
        "commands": [], "acks_received": [],
        "setpoints": 0, "setpoint_wall_s": [], "setpoint_first": None,
        "replies_sent": 0, "garbage_bytes_sent": 0, "invalid_frames_sent": 0,
        "sensors_after_misbehaving": 0, "bad_frames_received": 0,
        "late_acks": [],
        "end": None,
    }
    armed = args.armed
    custom_mode = 0
    pending_accept = []  # (due time, command)
    late = {}  # command -> (wall s, sensor time µs) of its first transmission
    late_done = set()
    sensor_us = [0]  # time of the latest HIL_SENSOR
    misbehaving = False
    last_input = None
    next_hb = time.monotonic()

    def heartbeat():
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (ARMED if armed else 0)
        send(m.heartbeat_encode(mav.MAV_TYPE_QUADROTOR, PX4, base, custom_mode,
                                mav.MAV_STATE_STANDBY))

    def ack(cmd, result):
        send(m.command_ack_encode(cmd, result, 0, 0, 255, 190))

    try:
        if args.mode != "silent":
            heartbeat()
            next_hb += 1.0
            if args.state_interval_us > 0:
                send(m.command_long_encode(0, 0, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                           mav.MAVLINK_MSG_ID_HIL_STATE_QUATERNION,
                                           args.state_interval_us, 0, 0, 0, 0, 0))
        while True:
            now = time.monotonic()
            if now > deadline:
                rep["end"] = "max-seconds"
                break
            if last_input is not None and now - last_input > args.idle_exit:
                rep["end"] = "idle"
                break
            if args.mode != "silent" and now >= next_hb:
                heartbeat()
                next_hb += 1.0
            for item in [p for p in pending_accept if p[0] <= now]:
                pending_accept.remove(item)
                ack(item[1], mav.MAV_RESULT_ACCEPTED)
            for cmd, (w0, us0) in list(late.items()):
                if now - w0 >= args.late_ack_s and sensor_us[0] - us0 >= args.late_ack_sim_s * 1e6:
                    del late[cmd]
                    late_done.add(cmd)
                    rep["late_acks"].append({"command": cmd, "wall_s": now - w0,
                                             "sim_s": (sensor_us[0] - us0) * 1e-6})
                    ack(cmd, mav.MAV_RESULT_ACCEPTED)
            data = link.read(0.05)
            if not data:
                continue
            last_input = time.monotonic()
            for msg in m.parse_buffer(data) or []:
                t = msg.get_type()
                if t == "BAD_DATA":
                    rep["bad_frames_received"] += 1
                elif t == "HIL_SENSOR":
                    n = len(rep["sensor_time_us"])
                    rep["sensor_time_us"].append(msg.time_usec)
                    rep["sensor_fields"].append(msg.fields_updated)
                    rep["sensor_ids"].append(msg.id)
                    sensor_us[0] = msg.time_usec
                    d = msg.to_dict()
                    d.pop("mavpackettype", None)
                    if rep["sensor_first"] is None:
                        rep["sensor_first"] = d
                    rep["sensor_last"] = d
                    if misbehaving:
                        rep["sensors_after_misbehaving"] += 1
                    if n >= args.after and args.mode in ("stall", "disconnect", "garbage"):
                        misbehaving = True
                    if misbehaving and args.mode == "stall":
                        continue
                    if misbehaving and args.mode == "disconnect":
                        rep["end"] = "disconnect"
                        raise Closed()
                    if misbehaving and args.mode == "garbage":
                        if rep["garbage_bytes_sent"] == 0:
                            # A CRC-valid frame with an impossible enum value (MAV_TYPE 200).
                            send(m.heartbeat_encode(200, PX4, 0, 0, 0))
                            rep["invalid_frames_sent"] += 1
                        if args.garbage_bursts > 0:
                            args.garbage_bursts -= 1
                            junk = bytes(rng.randrange(256) for _ in range(rng.randrange(5, 60)))
                            junk = b"\xfd" + junk + b"\xfd\x09"
                            link.write(junk)
                            rep["garbage_bytes_sent"] += len(junk)
                    if args.mode == "slow" and n >= args.after:
                        time.sleep(args.slow_ms / 1000.0)
                    controls = [args.throttle if armed else 0.0] * 4 + [0.0] * 12
                    flags = 0x0F if args.hitl else mav.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
                    send(m.hil_actuator_controls_encode(msg.time_usec, controls,
                                                        ARMED if armed else 0, flags))
                    rep["replies_sent"] += 1
                elif t == "HIL_GPS":
                    rep["gps_time_us"].append(msg.time_usec)
                    rep["gps_ids"].append(msg.id)
                    if rep["gps_first"] is None:
                        d = msg.to_dict()
                        d.pop("mavpackettype", None)
                        rep["gps_first"] = d
                elif t == "HIL_STATE_QUATERNION":
                    rep["state_count"] += 1
                    if rep["state_first"] is None:
                        d = msg.to_dict()
                        d.pop("mavpackettype", None)
                        rep["state_first"] = d
                elif t == "HEARTBEAT":
                    rep["gcs_heartbeats"] += 1
                    rep["gcs_heartbeat_types"].append(msg.type)
                elif t == "COMMAND_ACK":
                    rep["acks_received"].append([msg.command, msg.result])
                elif t == "SET_POSITION_TARGET_LOCAL_NED":
                    rep["setpoints"] += 1
                    rep["setpoint_wall_s"].append(time.monotonic() - start)
                    if rep["setpoint_first"] is None:
                        d = msg.to_dict()
                        d.pop("mavpackettype", None)
                        rep["setpoint_first"] = d
                elif t == "COMMAND_LONG":
                    rep["commands"].append({
                        "command": msg.command, "confirmation": msg.confirmation,
                        "wall_s": time.monotonic() - start,
                        "params": [msg.param1, msg.param2, msg.param3, msg.param4,
                                   msg.param5, msg.param6, msg.param7],
                        "target": [msg.target_system, msg.target_component],
                    })
                    cmd = msg.command
                    if cmd in args.ignore:
                        continue
                    if cmd in args.late_ack and cmd not in late_done:
                        late.setdefault(cmd, (time.monotonic(), sensor_us[0]))
                        continue
                    if cmd in rejects:
                        ack(cmd, rejects[cmd])
                        continue
                    if cmd in args.in_progress:
                        ack(cmd, mav.MAV_RESULT_IN_PROGRESS)
                        pending_accept.append((time.monotonic() + args.in_progress_s, cmd))
                        continue
                    if cmd == mav.MAV_CMD_COMPONENT_ARM_DISARM:
                        armed = msg.param1 > 0.5
                    elif cmd == mav.MAV_CMD_DO_SET_MODE:
                        custom_mode = (int(msg.param2) << 16) | (int(msg.param3) << 24)
                    ack(cmd, mav.MAV_RESULT_ACCEPTED)
    except Closed:
        rep["end"] = rep["end"] or "closed"
    finally:
        with open(args.out + ".tmp", "w") as f:
            json.dump(finite(rep), f, allow_nan=False)
        os.replace(args.out + ".tmp", args.out)
        link.close()
        if link_fd_extra is not None:
            os.close(link_fd_extra)
    return 0


if __name__ == "__main__":
    sys.exit(main())
