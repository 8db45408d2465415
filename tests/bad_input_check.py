#!/usr/bin/python3
"""Bad input on the suite's topics: NaN, negative and absurd battery voltages; touch bitmasks
with undefined bits; a 1 kHz flood of touch readings; empty, malformed and unknown person ids;
touch events of an unknown kind; control arrays of the wrong length. Every node keeps running
(each still answers good input afterwards), counts what it refused, and learns nothing from it.

Each test stands alone: it sets up the state it needs (a battery level, no episode under way)
and asserts that premise instead of assuming an earlier test left it, so the tests pass or fail
the same in any order; a missing premise (a table that should exist, a status that never comes)
is a failure, not a skip."""
import math
import os
import shutil
import time
import unittest

import rospy
import rostest
import yaml
from miro2_msg.msg import BatteryState
from miro_rl_msgs.msg import (BatteryVoltage, BehaviourStatus, EnergyDecision, EnergyStatus, EngagementStatus, Person,
                              TouchEvent)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32MultiArray, String, UInt16, UInt32MultiArray

from helpers import report, Latest, parse_summary, publisher as pub, wait_for

BAD_VOLTAGES = [float("nan"), float("inf"), float("-inf"), -4.8, 0.0, 1e9, 250.0]


class BadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.energy = Latest("energy/status", EnergyStatus)
        cls.decision = Latest("energy/decision", EnergyDecision)
        cls.engagement = Latest("engagement/status", EngagementStatus)
        cls.touch = Latest("touch", TouchEvent)
        cls.relayed = Latest("battery_voltage", BatteryVoltage)
        cls.voltage = pub("battery_voltage", BatteryVoltage)
        cls.battery = pub("/miro/sensors/battery", BatteryState)
        cls.head = pub("/miro/sensors/touch_head", UInt16)
        cls.person = pub("person", Person)
        cls.touch_event = pub("touch", TouchEvent)
        cls.behaviour = Latest("behaviour/status", BehaviourStatus)
        cls.energy_decision = pub("energy/decision", EnergyDecision)
        assert wait_for(lambda: cls.energy.msg and cls.engagement.msg, 20), "no status from the learners"

    def send_voltage(self, v, n=10):
        for _ in range(n):
            msg = BatteryVoltage(voltage=v)
            msg.header.stamp = rospy.Time.now()
            self.voltage.publish(msg)
            time.sleep(0.01)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(rospy.get_param("~data_dir"), ignore_errors=True)

    def no_episode(self):
        """No episode under way (the last person's timeout has passed), or the test fails."""
        self.assertTrue(wait_for(lambda: self.engagement.msg.person == "", 10),
                        "an episode with %r is still under way" % self.engagement.msg.person)

    def test_battery_voltages(self):
        self.send_voltage(5.1, 30)
        self.assertTrue(wait_for(lambda: self.energy.msg.level == 5, 5), "good 5.1 V reading not followed")
        before = self.energy.msg
        for v in BAD_VOLTAGES:
            self.send_voltage(v)
        self.assertTrue(wait_for(lambda: self.energy.msg.rejected_readings >= before.rejected_readings + 70, 5),
                        "rejected_readings %d -> %d" % (before.rejected_readings, self.energy.msg.rejected_readings))
        time.sleep(0.5)
        after = self.energy.msg
        report("battery_learner refused %d readings" % (after.rejected_readings - before.rejected_readings))
        self.assertEqual(after.level, before.level)
        self.assertEqual(after.action, "play")
        self.assertEqual(after.online_updates, before.online_updates, "learned from bad readings")
        self.assertEqual(list(after.q_play), list(before.q_play))
        self.assertTrue(math.isfinite(after.voltage) and abs(after.voltage - 5.1) < 0.05, after.voltage)

    def test_robot_battery_messages(self):
        n = self.relayed.count
        for v in BAD_VOLTAGES:
            for _ in range(5):
                self.battery.publish(BatteryState(voltage=v))
                time.sleep(0.01)
        time.sleep(0.5)
        self.assertEqual(self.relayed.count, n, "the bridge relayed bad battery readings")
        for _ in range(10):
            self.battery.publish(BatteryState(voltage=5.05))
            time.sleep(0.02)
        self.assertTrue(wait_for(lambda: self.relayed.count > n, 5), "the bridge stopped relaying")
        self.assertAlmostEqual(self.relayed.msg.voltage, 5.05, places=3)

    def test_touch_bitmasks(self):
        n = self.touch.count
        for _ in range(20):
            self.head.publish(UInt16(0xC000))
            self.head.publish(UInt16(0xC010))
            time.sleep(0.01)
        self.head.publish(UInt16(0))
        time.sleep(0.5)
        self.assertEqual(self.touch.count, n, "undefined touch bits made an event")
        # A 1 kHz flood of pats and releases for 2 s: debounced, never more than one per 0.25 s.
        rate, sent, start = rospy.Rate(1000), 0, time.time()
        while time.time() - start < 2.0:
            self.head.publish(UInt16(0x0010 if sent % 2 == 0 else 0))
            sent += 1
            rate.sleep()
        self.head.publish(UInt16(0))
        elapsed = time.time() - start
        time.sleep(0.5)
        flood_events = self.touch.count - n
        report("flood: %d readings in %.2f s (%.0f Hz) -> %d head pats" % (sent, elapsed, sent / elapsed, flood_events))
        self.assertLessEqual(flood_events, int(elapsed / 0.25) + 1)
        # Still alive: one real pat makes one event.
        n = self.touch.count
        self.head.publish(UInt16(0x0010))
        time.sleep(0.1)
        self.head.publish(UInt16(0))
        self.assertTrue(wait_for(lambda: self.touch.count > n, 3), "the bridge stopped reporting pats")
        self.assertEqual(self.touch.msg.kind, "head_pat")

    def test_person_ids_and_touch_kinds(self):
        self.no_episode()
        before = self.engagement.msg
        bad = [Person(id="", confidence=0.9), Person(id="../../etc/passwd", confidence=0.9),
               Person(id="al ice", confidence=0.9), Person(id="x" * 300, confidence=0.9),
               Person(id="alice", confidence=float("nan")), Person(id="alice", confidence=7.0)]
        for m in bad * 3:
            self.person.publish(m)
            time.sleep(0.02)
        for kind in ["", "tickle", "HEAD_PAT"]:
            self.touch_event.publish(TouchEvent(kind=kind))
            time.sleep(0.02)
        want = before.rejected_inputs + 3 * len(bad) + 3
        self.assertTrue(wait_for(lambda: self.engagement.msg.rejected_inputs >= want, 5),
                        "rejected_inputs %d, want %d" % (self.engagement.msg.rejected_inputs, want))
        self.assertEqual(self.engagement.msg.person, "", "a refused person started an episode")
        # A valid id that is not in `persons` is someone the recogniser knows (enrolled in its
        # gallery) but the learner was not told of: under `unknown_person: guest` they get a table
        # of their own and never learn into the guests' shared one.
        for _ in range(10):
            self.person.publish(Person(id="mallory", confidence=0.9))
            time.sleep(0.05)
        self.assertTrue(wait_for(lambda: self.engagement.msg.person != "", 5), "no episode with mallory")
        s = self.engagement.msg
        report("mallory engaged as %r; persons with tables: %s" % (s.person, list(s.persons)))
        self.assertEqual(s.person, "mallory")
        self.assertIn("mallory", s.persons)
        data_dir = rospy.get_param("~data_dir")
        # Registered persons get a table at start, saved at once: it must exist and still be blank.
        alice = os.path.join(data_dir, "engagement_alice.yaml")
        self.assertTrue(os.path.isfile(alice), "%s is missing: the learner saves every table at start" % alice)
        with open(alice) as fh:
            table = yaml.safe_load(fh)
        self.assertEqual(table["person"], "alice")
        self.assertTrue(all(q == 0 for row in table["q"] for q in row), table["q"])

    def test_control_arrays(self):
        summary = Latest("/rogue/mock/summary", String)
        self.assertTrue(wait_for(lambda: summary.msg, 10), "no summary from the rogue mock")
        before = parse_summary(summary.msg.data)["rejected_controls"]
        joints = pub("/rogue/control/kinematic_joints", JointState)
        cosmetic = pub("/rogue/control/cosmetic_joints", Float32MultiArray)
        illum = pub("/rogue/control/illum", UInt32MultiArray)
        for _ in range(3):
            joints.publish(JointState(position=[0.1, 0.2, 0.3]))
            cosmetic.publish(Float32MultiArray(data=[0.5] * 5))
            illum.publish(UInt32MultiArray(data=[0xFF0000FF] * 2))
            time.sleep(0.05)
        self.assertTrue(wait_for(lambda: parse_summary(summary.msg.data)["rejected_controls"] >= before + 9, 5),
                        summary.msg.data)
        n = parse_summary(summary.msg.data)["rejected_controls"]
        joints.publish(JointState(position=[0.0, 0.5, 0.0, 0.0]))
        cosmetic.publish(Float32MultiArray(data=[0.5] * 6))
        illum.publish(UInt32MultiArray(data=[0xFF0000FF] * 6))
        time.sleep(0.5)
        self.assertEqual(parse_summary(summary.msg.data)["rejected_controls"], n, "good controls refused")
        report("rogue mock refused %d wrong-length control arrays" % (n - before))

    def test_garbage_energy_decisions(self):
        # The test plays the battery learner: go to dock pauses engagement and sends the bridge home.
        # The suite's own battery learner publishes on the same topic: once its battery data has
        # gone stale (no reading for 5 s) it has re-sent its decision in force and then stays
        # silent until readings come back, so the decisions below are the last ones sent.
        self.assertTrue(wait_for(lambda: "battery" in self.energy.msg.stale, 15),
                        "the battery learner's data never went stale")
        self.energy_decision.publish(EnergyDecision(action=EnergyDecision.ACTION_GO_TO_DOCK))
        self.assertTrue(wait_for(lambda: self.engagement.msg.paused, 5), "go_to_dock did not pause engagement")
        docking = (BehaviourStatus.BEHAVIOUR_GO_TO_DOCK, BehaviourStatus.BEHAVIOUR_DOCKED)
        self.assertTrue(wait_for(lambda: self.behaviour.msg and self.behaviour.msg.behaviour in docking, 5),
                        "the bridge did not go to dock: %s" % self.behaviour.msg)
        before = self.engagement.msg.rejected_inputs
        garbage = ["", "resume", "PLAY", "Play", "play ", " play", "play\n", "playing", "sleep", "x" * 300]
        for a in garbage:
            self.energy_decision.publish(EnergyDecision(action=a))
            time.sleep(0.05)
        want = before + len(garbage)
        self.assertTrue(wait_for(lambda: self.engagement.msg.rejected_inputs >= want, 5),
                        "rejected_inputs %d, want %d" % (self.engagement.msg.rejected_inputs, want))
        time.sleep(0.5)
        self.assertTrue(self.engagement.msg.paused, "a garbage energy decision resumed engagement")
        self.assertIn(self.behaviour.msg.behaviour, docking, "a garbage energy decision moved the bridge")
        age = self.behaviour.msg.energy_decision_age
        self.assertGreaterEqual(age, 0.5, "a garbage decision counted as a fresh one on the bridge (age %.2f s)" % age)
        report("garbage energy decisions: %d refused, engagement still paused, bridge still %s"
               % (self.engagement.msg.rejected_inputs - before, self.behaviour.msg.behaviour))
        # A real play resumes both.
        self.energy_decision.publish(EnergyDecision(action=EnergyDecision.ACTION_PLAY))
        self.assertTrue(wait_for(lambda: not self.engagement.msg.paused, 5), "play did not resume engagement")
        self.assertTrue(wait_for(lambda: self.behaviour.msg.behaviour not in docking, 5), self.behaviour.msg)

    def test_still_deciding(self):
        # The battery learner decides from good readings whatever came before: 4.3 V is level 1.
        self.send_voltage(5.1, 30)
        self.assertTrue(wait_for(lambda: self.energy.msg.level == 5, 5), "good 5.1 V reading not followed")
        self.assertTrue(wait_for(lambda: self.decision.msg and self.decision.msg.action == "play", 5),
                        "no play decision at 5.1 V")
        for _ in range(40):
            self.battery.publish(BatteryState(voltage=4.3))
            time.sleep(0.02)
        self.assertTrue(wait_for(lambda: self.decision.msg and self.decision.msg.action == "go_to_dock", 5),
                        "no go-to-dock decision at 4.3 V")
        report("decision at 4.3 V: " + self.decision.msg.reason)


if __name__ == "__main__":
    rospy.init_node("bad_input_check")
    rostest.rosrun("miro_rl", "bad_input", BadInput)
