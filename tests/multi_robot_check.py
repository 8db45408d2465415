#!/usr/bin/python3
"""Several robots on one master: robot1 meets only alice and robot2 only bob, each robot's
learners act only for their own robot, and no topic leaks out of the robot namespaces."""
import os
import shutil
import time
import unittest

import rospy
import rostest
from miro_rl_msgs.msg import EngagementAction, MotionState
from std_srvs.srv import Trigger

from helpers import report, Latest, wait_for

ROBOTS = {"robot1": "alice", "robot2": "bob"}


class MultiRobot(unittest.TestCase):
    def test_namespaces_are_isolated(self):
        duration = rospy.get_param("~duration", 30.0)
        actions = {r: Latest("/%s/engagement/action" % r, EngagementAction) for r in ROBOTS}
        motion = {r: Latest("/%s/motion_state" % r, MotionState) for r in ROBOTS}
        self.assertTrue(wait_for(lambda: all(a.count for a in actions.values()), 30), "a robot never acted")
        time.sleep(duration)
        for robot, person in ROBOTS.items():
            persons = {m.person for _, m in actions[robot].all}
            report("%s: %d actions, persons %s" % (robot, actions[robot].count, sorted(persons)))
            self.assertEqual(persons, {person})
            # The bridge of each robot carries out its own learner's actions only.
            # (Actions from before this node's subscription connected are not counted.)
            seqs = {m.seq for _, m in actions[robot].all}
            carried = {m.action_seq for _, m in motion[robot].all if m.action_seq >= min(seqs)}
            self.assertTrue(carried, "%s's bridge carried out no action" % robot)
            self.assertTrue(carried <= seqs, "%s's bridge ran actions it was not sent: %s" % (robot, carried - seqs))
        topics = [t for t, _ in rospy.get_published_topics()]
        stray = [t for t in topics if not t.startswith(("/robot1/", "/robot2/", "/rosout"))]
        self.assertEqual(stray, [], "topics outside the robot namespaces")
        # Tables go to each robot's own folder; robot1 learned for alice, robot2 for bob.
        root = rospy.get_param("~data_root")
        for robot, person in ROBOTS.items():
            save = rospy.ServiceProxy("/%s/engagement_learner/save" % robot, Trigger)
            save.wait_for_service(10)
            self.assertTrue(save().success)
            self.assertTrue(os.path.exists(os.path.join(root, robot, "engagement_%s.yaml" % person)))
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    rospy.init_node("multi_robot_check")
    rostest.rosrun("miro_rl", "multi_robot", MultiRobot)
