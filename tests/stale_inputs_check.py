#!/usr/bin/python3
"""Stale inputs: the mock's battery stream is held back (mock/pause battery); within
battery_stale_after (plus a status period) the battery learner says so on EnergyStatus (`stale`
holds STALE_BATTERY, `battery_age` past the threshold), republishes its decision with `stale`
true, the same action and a reason saying "battery data stale for N s", and warns in /rosout;
when the stream comes back it says so (info), and status and decision are fresh again. The
other nodes report the ages of their inputs: the engagement learner's person stream is stale
from the start (no personas), its motion state fresh; the bridge knows how old the energy
decision is."""
import math
import shutil
import time
import unittest

import rospy
import rostest
from miro_rl_msgs.msg import BehaviourStatus, EnergyDecision, EnergyStatus, EngagementStatus
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

from helpers import report, Latest, publisher as pub, wait_for


class Rosout:
    """Lines a node logged to /rosout."""

    def __init__(self):
        self.lines = []
        rospy.Subscriber("/rosout", Log, self._on)

    def _on(self, m):
        self.lines.append((time.time(), m.level, m.name, m.msg))

    def find(self, node, text, level, since):
        return [l for l in self.lines if l[0] >= since and l[2].endswith(node) and text in l[3] and l[1] == level]


class StaleInputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.after = rospy.get_param("~battery_stale_after")
        cls.rosout = Rosout()
        cls.energy = Latest("energy/status", EnergyStatus)
        cls.decision = Latest("energy/decision", EnergyDecision)
        cls.engagement = Latest("engagement/status", EngagementStatus)
        cls.behaviour = Latest("behaviour/status", BehaviourStatus)
        cls.pause = pub("mock/pause", String, latch=True)

    @classmethod
    def tearDownClass(cls):
        cls.pause.publish(String(""))
        shutil.rmtree(rospy.get_param("~data_dir"), ignore_errors=True)

    def fresh(self):
        m = self.energy.msg
        return m and EnergyStatus.STALE_BATTERY not in m.stale and m.battery_age < 1.0

    def test_battery_stream_goes_stale_and_recovers(self):
        self.assertTrue(wait_for(self.fresh, 20), "no fresh battery data on energy/status: %s" % self.energy.msg)
        self.assertTrue(wait_for(lambda: self.decision.msg, 10), "no energy decision")
        d0 = self.decision.msg
        self.assertFalse(d0.stale, d0)
        self.assertIn(d0.action, (EnergyDecision.ACTION_PLAY, EnergyDecision.ACTION_GO_TO_DOCK))
        self.assertTrue(0.0 <= d0.battery_age < 1.0, d0.battery_age)

        t0 = time.time()
        self.pause.publish(String("battery"))
        self.assertTrue(wait_for(lambda: EnergyStatus.STALE_BATTERY in self.energy.msg.stale, self.after + 5),
                        "battery never reported stale: %s" % self.energy.msg)
        took = time.time() - t0
        s = self.energy.msg
        self.assertGreaterEqual(s.battery_age, self.after - 0.1, s.battery_age)
        self.assertTrue(wait_for(lambda: self.decision.msg.stale, 3), "the decision does not say it is stale")
        d = self.decision.msg
        self.assertEqual(d.action, d0.action, "the decision changed on stale data")
        self.assertIn("battery data stale for", d.reason)
        self.assertGreaterEqual(d.battery_age, self.after - 0.1, d.battery_age)
        self.assertTrue(wait_for(lambda: self.rosout.find("battery_learner", "battery data stale", Log.WARN, t0), 3),
                        "no warning in /rosout")
        report("battery paused: stale on energy/status after %.2f s (threshold %.1f s); decision: %s"
               % (took, self.after, d.reason))
        # It stays stale, and no second warning comes while it does.
        time.sleep(2.0)
        self.assertIn(EnergyStatus.STALE_BATTERY, self.energy.msg.stale)
        self.assertEqual(len(self.rosout.find("battery_learner", "battery data stale", Log.WARN, t0)), 1)

        t1 = time.time()
        self.pause.publish(String(""))
        self.assertTrue(wait_for(self.fresh, 5), "battery never recovered: %s" % self.energy.msg)
        self.assertTrue(wait_for(lambda: not self.decision.msg.stale, 3), "the decision still says stale")
        self.assertTrue(wait_for(lambda: self.rosout.find("battery_learner", "battery readings back", Log.INFO, t1), 3),
                        "no info in /rosout on recovery")
        report("battery resumed: fresh again after %.2f s" % (time.time() - t1))

    def test_other_input_ages(self):
        self.assertTrue(wait_for(lambda: self.engagement.msg and EngagementStatus.STALE_PERSON in self.engagement.msg.stale,
                                 10), "no person, yet the person stream is not stale: %s" % self.engagement.msg)
        e = self.engagement.msg
        self.assertTrue(math.isinf(e.person_age), e.person_age)
        self.assertTrue(wait_for(lambda: self.engagement.msg.motion_state_age < 1.0, 10), self.engagement.msg)
        self.assertNotIn(EngagementStatus.STALE_MOTION_STATE, self.engagement.msg.stale)
        self.assertTrue(math.isfinite(self.engagement.msg.energy_decision_age), self.engagement.msg)
        self.assertTrue(wait_for(lambda: self.behaviour.msg and math.isfinite(self.behaviour.msg.energy_decision_age),
                                 10), "the bridge does not know the energy decision's age: %s" % self.behaviour.msg)
        b = self.behaviour.msg
        self.assertTrue(math.isinf(b.faces_age) and math.isinf(b.sound_age), b)
        self.assertTrue(wait_for(lambda: self.energy.msg.motion_state_age < 1.0, 10), self.energy.msg)
        report("ages: person %s, engagement motion_state %.2f s, bridge energy_decision %.1f s"
               % (e.person_age, self.engagement.msg.motion_state_age, b.energy_decision_age))


if __name__ == "__main__":
    rospy.init_node("stale_inputs_check")
    rostest.rosrun("miro_rl", "stale_inputs", StaleInputs)
