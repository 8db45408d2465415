#!/usr/bin/python3
"""Engagement against the mock's scripted personas: each persona's preferred action gains
probability in the states the robot visits with that person, and every person keeps a table of
their own (saved as engagement_<id>.yaml, the two differing in what they prefer)."""
import os
import shutil
import time
import unittest

import rospy
import rostest
import yaml
from miro_rl_msgs.msg import EngagementAction, TouchEvent
from std_srvs.srv import Trigger

from helpers import report, Latest, wait_for

ACTIONS = ["track_ball", "respond_to_sound", "detect_face"]


class Engagement(unittest.TestCase):
    def test_learns_each_persona_in_its_own_table(self):
        duration = rospy.get_param("~duration", 100.0)
        data_dir = rospy.get_param("~data_dir")
        personas = {}
        for f in rospy.get_param("~personas"):
            with open(f) as fh:
                p = yaml.safe_load(fh)
            personas[p["name"]] = p["likes"]
        actions = Latest("engagement/action", EngagementAction)
        touches = Latest("touch", TouchEvent)
        self.assertTrue(wait_for(lambda: actions.count, 30), "no engagement action within 30 s")
        time.sleep(duration)

        # p(liked action) when first and last chosen, per (person, state).
        first, last, visits = {}, {}, {}
        for _, m in actions.all:
            key = (m.person, m.state)
            liked = personas.get(m.person, {}).get(m.state)
            if liked is None:
                continue
            p = m.probabilities[ACTIONS.index(liked)]
            first.setdefault(key, p)
            last[key] = p
            visits[key] = visits.get(key, 0) + 1
        kinds = [m.kind for _, m in touches.all]
        report("%d actions in %.0f s; %d head pats, %d body pats, %d end signals" % (
            actions.count, duration, kinds.count("head_pat"), kinds.count("body_pat"), kinds.count("end_signal")))
        self.assertGreater(kinds.count("end_signal"), 0, "no user ever gave the end signal")
        for key in sorted(visits):
            report("  %-6s %-20s %3d choices  p(liked) %.3f -> %.3f" % (key + (visits[key], first[key], last[key])))
        # The test personas pat only what they like (no stray pats), so the liked action's
        # probability never falls; a state whose liked action the robot never happened to try
        # stays at 1/3. The verdict: in each persona's most visited state it rises by more than
        # 0.3, and over all states visited four times or more, weighted by visits, it ends above 0.6.
        for person in personas:
            keys = [k for k in visits if k[0] == person and visits[k] >= 4]
            self.assertTrue(keys, "no state visited four times with %s" % person)
            for k in keys:
                self.assertGreaterEqual(last[k], first[k] - 1e-9, "p(liked) fell for %s in %s" % k)
            top = max(keys, key=lambda k: visits[k])
            self.assertGreater(last[top] - first[top], 0.3, "p(liked) did not rise for %s in %s" % top)
            mean_last = sum(last[k] * visits[k] for k in keys) / sum(visits[k] for k in keys)
            report("  %s: p(liked) ends at %.3f on average (weighted by visits)" % (person, mean_last))
            self.assertGreater(mean_last, 0.6, "%s: mean p(liked) only %.3f" % (person, mean_last))

        # One table per person, saved on request; the two differ where their likes differ.
        save = rospy.ServiceProxy("engagement_learner/save", Trigger)
        save.wait_for_service(10)
        r = save()
        self.assertTrue(r.success, r.message)
        tables = {}
        for person in personas:
            path = os.path.join(data_dir, "engagement_%s.yaml" % person)
            self.assertTrue(os.path.exists(path), path)
            with open(path) as fh:
                tables[person] = yaml.safe_load(fh)
        a, b = (tables[p] for p in sorted(personas))
        self.assertNotEqual(a["q"], b["q"])
        # The greedy action differs in a state both learned in and both personas disagree on.
        states = a["states"]
        differs = []
        for i, s in enumerate(states):
            likes = [personas[p].get(s) for p in sorted(personas)]
            if likes[0] == likes[1]:
                continue
            ga = max(range(3), key=lambda j: a["q"][i][j])
            gb = max(range(3), key=lambda j: b["q"][i][j])
            if max(a["q"][i]) > 0 and max(b["q"][i]) > 0 and ga != gb:
                differs.append(s)
        report("  greedy actions differ in: %s" % ", ".join(differs))
        self.assertTrue(differs, "the two persons' tables prefer the same actions")
        shutil.rmtree(data_dir, ignore_errors=True)


if __name__ == "__main__":
    rospy.init_node("engagement_check")
    rostest.rosrun("miro_rl", "engagement", Engagement)
