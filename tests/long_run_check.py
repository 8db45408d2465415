#!/usr/bin/python3
"""Long accelerated run: the battery learner sends the robot to the dock before the mock's
battery ever runs flat, and engagement pauses while it charges (two-level arbitration)."""
import time
import unittest

import rospy
import rostest
from miro_rl_msgs.msg import EnergyDecision, EngagementAction, EngagementStatus, MotionState
from std_msgs.msg import String

from helpers import report, Latest, parse_summary, wait_for


class LongRun(unittest.TestCase):
    def test_docks_before_flat_and_pauses_engagement(self):
        duration = rospy.get_param("~duration", 90.0)
        summary = Latest("mock/summary", String)
        decisions = Latest("energy/decision", EnergyDecision)
        actions = Latest("engagement/action", EngagementAction)
        status = Latest("engagement/status", EngagementStatus)
        motion = Latest("motion_state", MotionState)
        self.assertTrue(wait_for(lambda: summary.msg, 20), "no mock summary")
        start = time.time()
        lowest, flat, docked_samples, paused_samples = 1.0, 0.0, 0, 0
        while time.time() - start < duration:
            time.sleep(0.1)
            s = parse_summary(summary.msg.data)
            lowest = min(lowest, s["lowest_charge"])
            flat = max(flat, s["flat_seconds"])
            if motion.msg is not None and motion.msg.behaviour == "docked":
                docked_samples += 1
            if status.msg is not None and status.msg.paused:
                paused_samples += 1
        s = parse_summary(summary.msg.data)
        docks = [m for _, m in decisions.all if m.action == "go_to_dock"]
        report("simulated %.1f battery hours in %.0f s: %d go-to-dock decisions, lowest charge %.3f, flat %.0f s"
              % (s["battery_hours"], duration, len(docks), lowest, flat))
        for m in docks[:3]:
            report("  reason: " + m.reason)
        self.assertEqual(flat, 0.0, "the battery ran flat")
        self.assertGreater(lowest, 0.0)
        self.assertGreaterEqual(len(docks), 2, "the robot should have gone to charge at least twice")
        self.assertTrue(all(m.level <= 1 for m in docks), [m.level for m in docks])
        self.assertGreater(docked_samples, 0, "the robot never reached the dock")
        self.assertGreater(paused_samples, 0, "engagement never paused")
        self.assertGreater(actions.count, 0, "engagement never acted")
        # Arbitration: no engagement action is chosen while the energy level says go to dock.
        windows = []
        times = [(t, m.action) for t, m in decisions.all]
        for i, (t, a) in enumerate(times):
            if a == "go_to_dock":
                end = times[i + 1][0] if i + 1 < len(times) else time.time()
                windows.append((t + 0.3, end))
        during = [m for t, m in actions.all if any(a <= t <= b for a, b in windows)]
        report("  %d engagement actions in all, %d while sent to charge (%d windows)" % (actions.count, len(during), len(windows)))
        self.assertEqual(during, [], "engagement acted while the robot was sent to charge")


if __name__ == "__main__":
    rospy.init_node("long_run_check")
    rostest.rosrun("miro_rl", "long_run", LongRun)
