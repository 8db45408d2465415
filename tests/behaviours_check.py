#!/usr/bin/python3
"""The behaviours do what their names say, against the mock (tests/world_behaviours.yaml):
track_ball ends with the ball centred at the approach distance; a ball taken away leads to a
head scan, a turn and a reported loss; respond_to_sound ends facing the sound source within
10 degrees. The truth (robot pose, head yaw) is the mock's own sensors/odom and kinematic_joints."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose2D
from miro_rl_msgs.msg import MotionState, Sound
from std_msgs.msg import Float32MultiArray

from helpers import DEG, report, Latest, Robot, publisher as pub, wait_for, wrap


class Behaviours(Robot, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.watch_robot()
        cls.motion = Latest("motion_state", MotionState)
        cls.sound = Latest("sound", Sound)
        cls.teleport = pub("mock/teleport", Pose2D)
        cls.set_ball = pub("mock/set_ball", Float32MultiArray)
        assert wait_for(cls.robot_ready, 30), "no status, odom or joints"

    def outcome(self, since, label, timeout):
        return wait_for(lambda: [m for _, m in self.status.all[since:] if m.last_outcome == label], timeout)

    def test_1_the_ball_ends_centred_at_the_set_distance(self):
        ball = rospy.get_param("~world/ball")
        want = rospy.get_param("~approach_distance")
        offset = rospy.get_param("~camera_offset")
        n = self.act("track_ball")
        self.assertTrue(self.outcome(n, "ball_reached", 45), "no ball_reached within 45 s")
        time.sleep(1.5)
        x, y, th = self.pose()
        cx, cy = x + offset * math.cos(th), y + offset * math.sin(th)
        rng = math.hypot(ball["x"] - cx, ball["y"] - cy)
        bearing = wrap(math.atan2(ball["y"] - cy, ball["x"] - cx) - th)
        head = self.joints.msg.position[2]
        report("track_ball: ball_reached; 1.5 s later the ball is %.3f m from the cameras (set %.2f), %.1f deg off "
               "the body axis, head yaw %.1f deg, motion state %s"
               % (rng, want, bearing / DEG, head / DEG, self.motion.msg.engagement_state))
        self.assertLess(abs(rng - want), 0.05)
        self.assertLess(abs(bearing), 6 * DEG)
        self.assertLess(abs(wrap(bearing - head)), 6 * DEG, "the head is not on the ball")
        self.assertEqual(self.motion.msg.engagement_state, "tracking_ball")

    def test_2_a_lost_ball_leads_to_a_search(self):
        n = self.status.count
        t0 = time.time()
        x0, y0, th0 = self.pose()
        self.set_ball.publish(Float32MultiArray(data=[]))
        searching = wait_for(lambda: [t for t, m in self.status.all[n:] if m.activity == "searching_ball"], 5)
        self.assertTrue(searching, "no search after the ball went")
        yaws, turned = [], 0.0
        last = th0
        end = time.time() + 6.0
        while time.time() < end:
            time.sleep(0.05)
            yaws.append(self.joints.msg.position[2])
            th = self.pose()[2]
            turned += abs(wrap(th - last))
            last = th
        lost = self.outcome(n, "ball_lost", 3)
        report("lost ball: searching after %.2f s; in 6 s the head swept %.1f deg of yaw and the body turned %.0f deg; "
               "ball_lost %s; motion state %s" % (searching[0] - t0, (max(yaws) - min(yaws)) / DEG, turned / DEG,
                                                   "reported" if lost else "not reported", self.motion.msg.engagement_state))
        self.assertGreater(max(yaws) - min(yaws), 0.5, "the head did not scan")
        self.assertGreater(turned, 0.5, "the body did not turn to search")
        self.assertTrue(lost, "the loss was not reported")
        self.assertEqual(self.motion.msg.engagement_state, "inactive")

    def test_3_it_ends_facing_a_sound(self):
        src = rospy.get_param("~world/sounds")[0]
        n_odom = self.odom.count
        self.teleport.publish(Pose2D(0.3, 0.0, 0.0))

        def there():
            # Odometry from after the teleport shows the robot there (it may be turning in place).
            return self.odom.count > n_odom and math.hypot(self.pose()[0] - 0.3, self.pose()[1]) < 0.02

        moved = wait_for(there, 5)
        self.assertTrue(moved, "the teleport to (0.3, 0) did not show on odometry within 5 s: %s" % (self.pose(),))
        x, y, th = self.pose()
        start_error = wrap(math.atan2(src["y"] - y, src["x"] - x) - th)
        n = self.act("respond_to_sound")
        sounds0 = self.sound.count
        self.assertTrue(self.outcome(n, "faced_sound", 40), "no faced_sound within 40 s (%d sounds heard)"
                        % (self.sound.count - sounds0))
        time.sleep(2.0 * src["every"])  # two more claps: it may turn again
        x, y, th = self.pose()
        error = wrap(math.atan2(src["y"] - y, src["x"] - x) - th)
        heard = [m for _, m in self.sound.all if _ > 0][sounds0:]
        report("respond_to_sound: source %.0f deg off at the start; ends %.1f deg off after %d sound events "
               "(confidences %s), motion state %s"
               % (start_error / DEG, error / DEG, len(heard), ", ".join("%.2f" % m.confidence for m in heard[:6]),
                  self.motion.msg.engagement_state))
        self.assertLess(abs(error), 10 * DEG)
        self.assertEqual(self.motion.msg.engagement_state, "responding_to_sound")


if __name__ == "__main__":
    rospy.init_node("behaviours_check")
    rostest.rosrun("miro_rl", "behaviours", Behaviours)
