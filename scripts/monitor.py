#!/usr/bin/python3
"""A live summary of what the suite is learning, one line a second (used by scripts/demo.sh).

    scripts/monitor.py [robot]    (after `source scripts/env.sh`)
"""
import math
import sys

import rospy
from miro_rl_msgs.msg import EnergyDecision, EnergyStatus, EngagementAction, EngagementStatus
from std_msgs.msg import String

robot = sys.argv[1] if len(sys.argv) > 1 else "miro"
state = {"energy": None, "engagement": None, "mock": "", "decision": None, "actions": 0}


def short(v):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else "%.2f" % v


def on_decision(m):
    state["decision"] = m
    print("[decision] %s: %s" % (m.action, m.reason), flush=True)


def on_action(m):
    state["actions"] += 1


def line(_event):
    e, g = state["energy"], state["engagement"]
    parts = []
    if e is not None:
        thr = "below %.2f V" % e.threshold_voltage if not math.isnan(e.threshold_voltage) else "none"
        parts.append("battery %s V level %d %s -> %s (threshold %s)" % (short(e.voltage), e.level, e.mode, e.action or "-", thr))
    if g is not None:
        who = g.person or "nobody"
        p = ""
        if g.probabilities and g.person:
            row = g.states.index(g.state) if g.state in g.states else 0
            n = len(g.actions)
            probs = g.probabilities[row * n:(row + 1) * n]
            q = g.q[row * n:(row + 1) * n]
            p = " in %s: %s" % (g.state, ", ".join("%s Q=%.1f p=%.2f" % (a, v, x) for a, v, x in zip(g.actions, q, probs)))
        parts.append("engaging %s%s T=%s%s actions=%d" % (
            who, " (paused)" if g.paused else "", short(g.temperature), p, state["actions"]))
    mock = dict(kv.split("=", 1) for kv in state["mock"].split() if "=" in kv)
    if mock:
        parts.append("mock: %s battery-h, charge %s, flat %s s" % (
            mock.get("battery_hours"), mock.get("charge"), mock.get("flat_seconds")))
    if parts:
        print(" | ".join(parts), flush=True)


rospy.init_node("miro_rl_monitor", anonymous=True)
ns = "/%s/" % robot
rospy.Subscriber(ns + "energy/status", EnergyStatus, lambda m: state.__setitem__("energy", m))
rospy.Subscriber(ns + "engagement/status", EngagementStatus, lambda m: state.__setitem__("engagement", m))
rospy.Subscriber(ns + "energy/decision", EnergyDecision, on_decision)
rospy.Subscriber(ns + "engagement/action", EngagementAction, on_action)
rospy.Subscriber(ns + "mock/summary", String, lambda m: state.__setitem__("mock", m.data))
rospy.Timer(rospy.Duration(1.0), line)
rospy.spin()
