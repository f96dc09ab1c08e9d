#!/usr/bin/env python3
"""The MAVLink bridge's acceptance script (issue 15), driven by pymavlink as a
ground station would: HEARTBEAT, ATTITUDE at >= 50 Hz, the parameter list, a
set and its read-back, arm, custom_mode 2 (single axis), SET_ATTITUDE_TARGET
for a 10 deg roll and ATTITUDE.roll within 2 deg of it after 3 s, then no
more heartbeats and the failsafe (disarmed, motors at minimum) within the
deadline. --refused adds refused PARAM_SETs (NaN, out of range); --garbage
adds garbage and truncated datagrams. Prints one line per step; exits 1 with
FAIL: ... on the first failure.

Usage: acceptance.py --connect udpin:127.0.0.1:14550 [--refused] [--garbage]
"""

import argparse
import math
import os
import random
import sys
import threading
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

MAV = mavutil.mavlink
# The bridge's ground-station timeout (3 s) + the lab link's (0.5 s) +
# slack for a shared machine.
FAILSAFE_DEADLINE_S = 3.0 + 0.5 + 2.0


def log(text):
    print(text, flush=True)


def fail(text):
    log("FAIL: " + text)
    sys.exit(1)


class Gcs:
    def __init__(self, url):
        self.m = mavutil.mavlink_connection(
            url, source_system=255, source_component=190, dialect="common"
        )
        self.lock = threading.Lock()
        self.beating = True
        self.last_beat = 0.0
        # Every STATUSTEXT seen, whatever was waited for.
        self.statustexts = []
        threading.Thread(target=self._beat, daemon=True).start()

    def _beat(self):
        while True:
            if self.beating:
                with self.lock:
                    self.m.mav.heartbeat_send(
                        MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0
                    )
                    self.last_beat = time.monotonic()
            time.sleep(1.0)

    def send(self, fn, *args):
        with self.lock:
            getattr(self.m.mav, fn)(*args)

    def wait(self, kind, timeout, cond=lambda m: True):
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            m = self.m.recv_match(blocking=True, timeout=left)
            if m is None or m.get_srcSystem() != 1:
                continue
            if m.get_type() == "STATUSTEXT":
                self.statustexts.append(m.text)
            if m.get_type() == kind and cond(m):
                return m

    def texts_since(self, mark, seconds=0.3):
        """The STATUSTEXTs after the first `mark`, reading on for `seconds`."""
        self.wait("NONE", seconds)
        return self.statustexts[mark:]

    def command(self, command, p1, p2=0.0):
        self.send("command_long_send", 1, 1, command, 0, p1, p2, 0, 0, 0, 0, 0)
        ack = self.wait("COMMAND_ACK", 5, lambda a: a.command == command)
        if ack is None:
            fail(f"no COMMAND_ACK for command {command}")
        return ack

    def param(self, name, timeout=5):
        self.send("param_request_read_send", 1, 1, name.encode(), -1)
        p = self.wait("PARAM_VALUE", timeout, lambda p: p.param_id == name)
        if p is None:
            fail(f"no PARAM_VALUE for {name}")
        return p.param_value


def armed(hb):
    return bool(hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED)


def step_heartbeat(g):
    hb = g.wait("HEARTBEAT", 60)
    if hb is None:
        fail("no HEARTBEAT from system 1 within 60 s")
    if (hb.type, hb.autopilot) != (MAV.MAV_TYPE_QUADROTOR, MAV.MAV_AUTOPILOT_GENERIC):
        fail(f"HEARTBEAT type/autopilot {hb.type}/{hb.autopilot}")
    if not hb.base_mode & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or armed(hb):
        fail(f"HEARTBEAT base_mode {hb.base_mode:#x}")
    log(f"HEARTBEAT: quadrotor, generic, base_mode {hb.base_mode:#x}, "
        f"custom_mode {hb.custom_mode}, system_status {hb.system_status}")


def step_attitude_rate(g):
    g.wait("ATTITUDE", 5)
    first = g.wait("ATTITUDE", 5)
    t0 = time.monotonic()
    n, last = 1, first
    while time.monotonic() - t0 < 2.0:
        m = g.wait("ATTITUDE", 1)
        if m is None:
            fail("ATTITUDE stopped")
        n, last = n + 1, m
    wall_s = time.monotonic() - t0
    vehicle_s = (last.time_boot_ms - first.time_boot_ms) / 1000.0
    rate = (n - 1) / vehicle_s
    log(f"ATTITUDE: {n} in {wall_s:.2f} s wall, {rate:.1f} Hz on the vehicle's clock, "
        f"{(n - 1) / wall_s:.1f} Hz received")
    if rate < 49.9:
        fail(f"ATTITUDE at {rate:.2f} Hz, below 50 Hz")
    for kind in ["SCALED_IMU", "SERVO_OUTPUT_RAW", "DISTANCE_SENSOR", "SYS_STATUS"]:
        if g.wait(kind, 3) is None:
            fail(f"no {kind}")
    log("SCALED_IMU, SERVO_OUTPUT_RAW, DISTANCE_SENSOR, SYS_STATUS: received")


def step_params(g):
    # The lab link opens at our first HEARTBEAT: allow it a moment.
    names = {}
    for _attempt in range(5):
        g.send("param_request_list_send", 1, 1)
        end = time.monotonic() + 2
        while time.monotonic() < end and len(names) < 16:
            p = g.wait("PARAM_VALUE", end - time.monotonic())
            if p is not None:
                names[p.param_index] = (p.param_id, p.param_value, p.param_count)
        if len(names) == 16:
            break
    if len(names) != 16:
        fail(f"PARAM list: {len(names)} of 16: {names}")
    listed = [names[i][0] for i in sorted(names)]
    for want in ["FILT_ALPHA", "ROLL_KP", "ROLL_KI", "ROLL_KD", "GCS_TIMEOUT"]:
        if want not in listed:
            fail(f"{want} not listed: {listed}")
    log(f"PARAM list: {', '.join(listed)}")
    g.send("param_set_send", 1, 1, b"FILT_ALPHA", 0.97, MAV.MAV_PARAM_TYPE_REAL32)
    p = g.wait("PARAM_VALUE", 5, lambda p: p.param_id == "FILT_ALPHA")
    if p is None or abs(p.param_value - 0.97) > 1e-6:
        fail(f"PARAM_SET FILT_ALPHA answered {p}")
    back = g.param("FILT_ALPHA")
    if abs(back - 0.97) > 1e-6:
        fail(f"FILT_ALPHA read back {back}")
    log(f"PARAM_SET FILT_ALPHA 0.97: read back {back:.6f}")


def step_refused(g):
    kp = g.param("ROLL_KP")
    for bad, why in [(float("nan"), "not a finite number"), (1000.0, "not in [0, 100]")]:
        mark = len(g.statustexts)
        g.send("param_set_send", 1, 1, b"ROLL_KP", bad, MAV.MAV_PARAM_TYPE_REAL32)
        p = g.wait("PARAM_VALUE", 5, lambda p: p.param_id == "ROLL_KP")
        if p is None or p.param_value != kp:
            fail(f"refused ROLL_KP={bad} answered {p}, expected the unchanged {kp}")
        texts = " | ".join(g.texts_since(mark))
        if "ROLL_KP=" not in texts or why not in texts:
            fail(f"refused ROLL_KP={bad}: no STATUSTEXT saying why: {texts!r}")
        log(f"PARAM_SET ROLL_KP={bad}: refused, still {p.param_value:.6f}, STATUSTEXT {texts!r}")
    if g.param("ROLL_KP") != kp:
        fail("ROLL_KP changed")


def step_garbage(g):
    rng = random.Random(15)
    frame = g.m.mav.heartbeat_encode(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    good = frame.pack(g.m.mav)
    sent = 0
    for i in range(300):
        kind = i % 3
        if kind == 0:
            d = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
        elif kind == 1:
            d = good[: rng.randrange(1, len(good))]
        else:
            b = bytearray(good)
            b[rng.randrange(1, len(b))] ^= 1 << rng.randrange(8)
            d = bytes(b)
        with g.lock:
            g.m.write(d)
        sent += 1
    # Still alive and answering; the rejected datagrams counted in SYS_STATUS.
    g.param("FILT_ALPHA")
    s = g.wait("SYS_STATUS", 5, lambda s: s.errors_count4 >= sent)
    if s is None:
        fail(f"SYS_STATUS.errors_count4 never reached the {sent} garbage datagrams")
    if g.wait("HEARTBEAT", 3) is None:
        fail("no HEARTBEAT after the garbage")
    log(f"garbage: {sent} datagrams sent, SYS_STATUS.errors_count4 = {s.errors_count4}, "
        "still answering")


def step_fly(g):
    mark = len(g.statustexts)
    ack = g.command(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    if ack.result != MAV.MAV_RESULT_ACCEPTED:
        fail(f"arm: COMMAND_ACK result {ack.result} ({' | '.join(g.texts_since(mark))})")
    if g.wait("HEARTBEAT", 3, armed) is None:
        fail("no armed HEARTBEAT")
    log("arm: accepted, HEARTBEAT armed")
    ack = g.command(MAV.MAV_CMD_DO_SET_MODE, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 2)
    if ack.result != MAV.MAV_RESULT_ACCEPTED:
        fail(f"DO_SET_MODE 2: result {ack.result}")
    hb = g.wait("HEARTBEAT", 3, lambda h: h.custom_mode == 2)
    if hb is None or not armed(hb):
        fail("no HEARTBEAT with custom_mode 2, armed")
    log("DO_SET_MODE custom_mode 2: accepted, HEARTBEAT custom_mode 2")
    target = math.radians(10.0)
    q = [math.cos(target / 2), math.sin(target / 2), 0.0, 0.0]
    ignore_rates = 0b111
    start = time.monotonic()
    while time.monotonic() - start < 3.0:
        g.send("set_attitude_target_send", 0, 1, 1, ignore_rates, q, 0, 0, 0, 0.5)
        g.wait("ATTITUDE", 0.1)
    rolls = []
    while len(rolls) < 10:
        m = g.wait("ATTITUDE", 1)
        if m is None:
            fail("ATTITUDE stopped")
        rolls.append(math.degrees(m.roll))
    worst = max(abs(r - 10.0) for r in rolls)
    log(f"SET_ATTITUDE_TARGET 10 deg: after 3 s ATTITUDE.roll {min(rolls):.2f}..{max(rolls):.2f} deg")
    if worst >= 2.0:
        fail(f"roll {rolls} not within 2 deg of 10 deg")


def step_failsafe(g):
    with g.lock:
        g.beating = False
        silent_from = g.last_beat
    hb = g.wait(
        "HEARTBEAT",
        FAILSAFE_DEADLINE_S + 2,
        lambda h: not armed(h) and h.system_status == MAV.MAV_STATE_CRITICAL,
    )
    if hb is None:
        fail("no failsafe HEARTBEAT (disarmed, MAV_STATE_CRITICAL)")
    servo = g.wait("SERVO_OUTPUT_RAW", 2)
    after = time.monotonic() - silent_from
    outputs = [servo.servo1_raw, servo.servo2_raw, servo.servo3_raw, servo.servo4_raw]
    log(f"failsafe: HEARTBEAT disarmed, CRITICAL {after:.2f} s after our last heartbeat; "
        f"SERVO_OUTPUT_RAW {outputs}")
    if outputs != [1000] * 4:
        fail(f"motors not at minimum: {outputs}")
    if after > FAILSAFE_DEADLINE_S + 1.0:
        fail(f"failsafe after {after:.2f} s, deadline {FAILSAFE_DEADLINE_S} s (+1 s heartbeat period)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True)
    ap.add_argument("--refused", action="store_true")
    ap.add_argument("--garbage", action="store_true")
    args = ap.parse_args()
    g = Gcs(args.connect)
    step_heartbeat(g)
    step_attitude_rate(g)
    step_params(g)
    if args.refused:
        step_refused(g)
    if args.garbage:
        step_garbage(g)
    step_fly(g)
    step_failsafe(g)
    log("PASS")


if __name__ == "__main__":
    main()
