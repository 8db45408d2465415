#!/usr/bin/python3
"""The soak's eyes and hands on the ROS graph (a child of scripts/soak.py, one per master: rospy
registers once, so the driver starts a new probe after every master restart).

Watches the suite's topics and prints one JSON line on stdout every 0.5 s: per topic the number of
messages, the arrival times of the last few, and the fields the driver checks. Reads commands on
stdin, one per line: `burst KIND` publishes a burst of bad input of that kind and answers
`{"burst": KIND, "sent": N}`. What is bad, and how it is published, follows tests/bad_input_check.py
and tests/vision_bad_input_check.py.

    soak_probe.py ROBOT [--vision]"""
import json
import os
import sys
import threading
import time

import rospy
from miro2_msg.msg import BatteryState
from miro_rl_msgs.msg import (AudioLevel, BatteryVoltage, BehaviourStatus, EnergyDecision, EnergyStatus, EngagementAction,
                              EngagementStatus, MotionState, Person, TouchEvent, VisionStatus)
from sensor_msgs.msg import CompressedImage
from std_msgs.msg import String, UInt16

KEEP = 8  # arrival times kept per topic


class Watch:
    def __init__(self, topic, cls, fields=None):
        self.n, self.arrivals, self.stamps, self.fields = 0, [], [], {}
        self.extract = fields
        self.lock = threading.Lock()
        rospy.Subscriber(topic, cls, self.on, queue_size=50)

    def on(self, m):
        now = time.time()
        with self.lock:
            self.n += 1
            self.arrivals = (self.arrivals + [now])[-KEEP:]
            h = getattr(m, "header", None)
            if h is not None:
                self.stamps = (self.stamps + [h.stamp.to_sec()])[-KEEP:]
            if self.extract:
                self.fields.update(self.extract(m, self.fields, now))

    def snapshot(self):
        with self.lock:
            return {"n": self.n, "arrivals": list(self.arrivals), "stamps": list(self.stamps), **self.fields}


def energy_fields(m, old, now):
    f = {"voltage": m.voltage, "level": m.level, "action": m.action, "mode": m.mode, "episodes": m.episodes,
         "online_updates": m.online_updates, "rejected_readings": m.rejected_readings}
    if "voltage" in old and old["voltage"] != m.voltage:
        f["voltage_changed"] = now
    return f


def engagement_fields(m, old, now):
    return {"person": m.person, "paused": m.paused, "persons": list(m.persons), "rejected_inputs": m.rejected_inputs,
            "episode_steps": m.episode_steps}


def summary_fields(m, old, now):
    out = {}
    for kv in m.data.split():
        if "=" in kv:
            k, v = kv.split("=", 1)
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return {"summary": out}


def main():
    robot = sys.argv[1]
    vision = "--vision" in sys.argv[2:]
    rospy.init_node("soak_probe", anonymous=True, disable_signals=True)
    ns = "/" + robot + "/"
    w = {
        "energy/status": Watch(ns + "energy/status", EnergyStatus, energy_fields),
        "energy/decision": Watch(ns + "energy/decision", EnergyDecision, lambda m, o, t: {"action": m.action}),
        "engagement/status": Watch(ns + "engagement/status", EngagementStatus, engagement_fields),
        "engagement/action": Watch(ns + "engagement/action", EngagementAction, lambda m, o, t: {"seq": m.seq}),
        "battery_voltage": Watch(ns + "battery_voltage", BatteryVoltage),
        "motion_state": Watch(ns + "motion_state", MotionState,
                              lambda m, o, t: {"behaviour": m.behaviour, "energy_mode": m.energy_mode}),
        "behaviour/status": Watch(ns + "behaviour/status", BehaviourStatus, lambda m, o, t: {"rejected": m.rejected}),
        "control/cmd_vel": Watch(ns + "control/cmd_vel", rospy.AnyMsg),
        "mock/summary": Watch(ns + "mock/summary", String, summary_fields),
        "audio_level": Watch(ns + "audio_level", AudioLevel,
                             lambda m, o, t: {"blocks": m.blocks, "refused": m.refused}),
        "person": Watch(ns + "person", Person, lambda m, o, t: {"id": m.id}),
    }
    if vision:
        w["vision/status"] = Watch(ns + "vision/status", VisionStatus,
                                   lambda m, o, t: {"frames": m.frames, "processed": m.processed,
                                                    "refused": m.refused, "last_refusal": m.last_refusal})
        w["sensors/caml/compressed"] = Watch(ns + "sensors/caml/compressed", rospy.AnyMsg)

    pubs = {
        "voltage": rospy.Publisher(ns + "battery_voltage", BatteryVoltage, queue_size=200),
        "battery": rospy.Publisher(ns + "sensors/battery", BatteryState, queue_size=200),
        "head": rospy.Publisher(ns + "sensors/touch_head", UInt16, queue_size=200),
        "person": rospy.Publisher(ns + "person", Person, queue_size=200),
        "touch": rospy.Publisher(ns + "touch", TouchEvent, queue_size=200),
        "decision": rospy.Publisher(ns + "energy/decision", EnergyDecision, queue_size=200),
        "action": rospy.Publisher(ns + "engagement/action", EngagementAction, queue_size=200),
    }
    if vision:
        pubs["caml"] = rospy.Publisher(ns + "sensors/caml/compressed", CompressedImage, queue_size=50)
    out_lock = threading.Lock()

    def emit(obj):
        with out_lock:
            sys.stdout.write(json.dumps(obj) + "\n")
            sys.stdout.flush()

    def connected(p, timeout=5.0):
        end = time.time() + timeout
        while p.get_num_connections() == 0 and time.time() < end:
            time.sleep(0.05)
        return p.get_num_connections() > 0

    def send(p, msgs, gap=0.005):
        if not connected(p):
            return 0
        for m in msgs:
            p.publish(m)
            time.sleep(gap)
        return len(msgs)

    nan, inf = float("nan"), float("inf")
    bad_volts = [nan, inf, -inf, -4.8, 0.0, 1e9, 250.0]

    def burst(kind):
        """Sends one burst; returns how many messages went out on connected topics, by topic."""
        sent = {}
        if kind == "voltage":
            sent["battery_voltage"] = send(pubs["voltage"], [BatteryVoltage(voltage=v) for v in bad_volts for _ in range(10)])
            sent["sensors/battery"] = send(pubs["battery"], [BatteryState(voltage=v) for v in bad_volts for _ in range(5)])
        elif kind == "touch":
            # Undefined bits (0xC000 and up), then a 1 kHz flood of pats for 1 s; the bridge debounces.
            bits = [UInt16(0xC000), UInt16(0xC010), UInt16(0xFFFF)] * 10
            sent["sensors/touch_head"] = send(pubs["head"], bits)
            sent["sensors/touch_head"] += send(pubs["head"], [UInt16(0x0010 if i % 2 == 0 else 0) for i in range(1000)],
                                               gap=0.001)
            sent["touch"] = send(pubs["touch"], [TouchEvent(kind=k) for k in ["", "tickle", "HEAD_PAT", "x" * 500]])
        elif kind == "person":
            bad = [Person(id="", confidence=0.9), Person(id="../../etc/passwd", confidence=0.9),
                   Person(id="al ice", confidence=0.9), Person(id="x" * 300, confidence=0.9),
                   Person(id="alice", confidence=nan), Person(id="alice", confidence=7.0),
                   Person(id="_root", confidence=0.5), Person(id="\u00e9\u00e9", confidence=0.5)]
            sent["person"] = send(pubs["person"], bad * 3, gap=0.02)
        elif kind == "decision":
            bad = [EnergyDecision(action=a, mode=mo, level=lv, voltage=v)
                   for a, mo, lv, v in [("garbage", "playing", 3, 5.0), ("", "", 0, nan), ("GO_TO_DOCK", "playing", 1, 4.2),
                                        ("play ", "charging", 200, inf), ("resume", "x" * 100, 6, -1.0)]]
            sent["energy/decision"] = send(pubs["decision"], bad * 2, gap=0.02)
            acts = [EngagementAction(seq=s, person=p, state=st, action=a, probabilities=pr, temperature=t)
                    for s, p, st, a, pr, t in [(10 ** 12, "alice", "inactive", "garbage", [0.3, 0.3, 0.4], 1.0),
                                                (0, "", "", "", [], nan),
                                                (7, "bob", "tracking_ball", "TRACK_BALL", [nan] * 3, -5.0),
                                                (2 ** 63, "x" * 300, "nowhere", "detect_face ", [1e9], inf)]]
            sent["engagement/action"] = send(pubs["action"], acts * 2, gap=0.02)
        elif kind == "frames" and "caml" in pubs:
            def img(fmt, data):
                m = CompressedImage(format=fmt, data=data)
                m.header.stamp = rospy.Time.now()
                return m
            good = b"\xff\xd8\xff\xe0" + b"\x00\x10JFIF" + os.urandom(64)
            bad = [img("jpeg", b""), img("jpeg", good[:7]), img("jpeg", b"\xff\xd8\xff\xe0" + os.urandom(5000)),
                   img("png", b"\x89PNG\r\n\x1a\n" + os.urandom(200)), img("jpeg", b"GIF89a" + os.urandom(100)),
                   img("", os.urandom(3000))]
            # The vision node keeps only the latest frame of each camera and drops the rest undecoded
            # when busy; amid the mock's 15 fps, a 1.5 s flood at 100 Hz makes sure some are looked at.
            sent["sensors/caml/compressed"] = send(pubs["caml"], bad * 25, gap=0.01)
        return sent

    def commands():
        for line in sys.stdin:
            parts = line.split()
            if len(parts) == 2 and parts[0] == "burst":
                try:
                    emit({"burst": parts[1], "sent": burst(parts[1])})
                except Exception as e:  # a probe error is the driver's to report, not a crash
                    emit({"burst": parts[1], "error": repr(e)})
        os._exit(0)  # stdin closed: the driver is gone

    threading.Thread(target=commands, daemon=True).start()
    while True:
        emit({"t": time.time(), "topics": {k: v.snapshot() for k, v in w.items()}})
        time.sleep(0.5)


if __name__ == "__main__":
    main()
