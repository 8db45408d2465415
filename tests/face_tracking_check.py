#!/usr/bin/python3
"""Detect face and track ball through the mock's cameras and the vision node (tests/face_tracking.test).

1. detect_face with nobody there scans; alice arrives (this test publishes mock/present) and is
   found; she stands, then walks sideways, and on the vision node's `faces` topic her face stays
   within ~centred_tolerance_deg of the head's axis (a face's bearing in its camera plus that
   camera's 27 degree divergence) in at least ~centred_fraction of the hold phase's half-second
   bins; the activity goes scanning_for_face -> holding_face.
2. She goes: the robot scans again (head sweeping) and reports face_lost, not a stall.
3. track_ball: the ball ends centred at the approach distance, on the vision node's `ball` topic
   and in the truth (mock/ball and sensors/odom).
4. The world has no sound sources: no `sound` event in the whole run although the robot's own
   motors were loud (audio_level with motors set is louder than without)."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose2D
from miro_rl_msgs.msg import AudioLevel, Ball, Faces, Sound
from std_msgs.msg import Float32MultiArray, String

from helpers import DEG, publisher, report, Latest, Robot, wait_for, wrap, yaw

DIVERGENCE = 27.0 * DEG  # miro_e::percept::CAMERA_DIVERGENCE: each camera looks out to its side
CAMERA_HEIGHT = 0.3      # miro_e::view: the cameras above the floor, and ahead of the body centre
CAMERA_FORWARD = 0.1
BALL_RADIUS = 0.0275


def head_relative(camera, bearing):
    """A bearing in `camera`'s frame, relative to the head's axis."""
    return bearing + (DIVERGENCE if camera == "left" else -DIVERGENCE)


def percentile(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * len(xs)))] if xs else float("nan")


class FaceTracking(Robot, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.t_start = time.time()
        cls.watch_robot()
        cls.faces = Latest("faces", Faces)
        cls.ball = Latest("ball", Ball)
        cls.sound = Latest("sound", Sound)
        cls.level = Latest("audio_level", AudioLevel)
        cls.world_ball = Latest("mock/ball", Float32MultiArray)
        cls.present = publisher("mock/present", String, latch=True)
        cls.teleport = publisher("mock/teleport", Pose2D)
        ok = wait_for(lambda: cls.robot_ready() and cls.faces.count > 10 and cls.ball.count > 10 and cls.level.msg, 60)
        assert ok, "no status, odom, joints, faces, ball or audio_level (faces %d, ball %d)" % (
            cls.faces.count, cls.ball.count)
        report("face_tracking: up after %.1f s" % (time.time() - cls.t_start))

    def statuses(self, since):
        return [m for _, m in self.status.all[since:]]

    def test_1_a_face_is_found_and_held_centred_while_the_person_walks(self):
        walk_start = rospy.get_param("~walk_start")
        walk_time = rospy.get_param("~walk_time")
        tol = rospy.get_param("~centred_tolerance_deg") * DEG
        fraction = rospy.get_param("~centred_fraction")
        self.present.publish(String(data=""))
        n = self.act("detect_face")
        self.assertTrue(wait_for(lambda: [m for m in self.statuses(n) if m.activity == "scanning_for_face"], 5),
                        "detect_face with nobody there does not scan")
        time.sleep(1.0)
        t_arrive = time.time()
        th0 = self.pose()[2]
        self.present.publish(String(data="alice"))
        held = wait_for(lambda: [t for t, m in self.status.all[n:] if m.activity == "holding_face"], 15)
        self.assertTrue(held, "alice's face was not found within 15 s of her arriving")
        t_held = held[0]
        activities = [m.activity for m in self.statuses(n)]
        first_hold = activities.index("holding_face")
        self.assertIn("scanning_for_face", activities[:first_hold], "no scan before the hold")
        t_end = t_arrive + walk_start + walk_time + 3.0
        while time.time() < t_end:
            time.sleep(0.1)
        th1 = self.pose()[2]
        # The hold phase: from the first hold to now, in half-second bins.
        errors, bins = [], {}
        for t, m in self.faces.all:
            if t < t_held:
                continue
            k = int((t - t_held) / 0.5)
            if not m.faces:  # a frame looked at with no face in it: measured, not centred
                bins.setdefault(k, math.inf)
                continue
            e = min(abs(head_relative(m.camera, f.bearing)) for f in m.faces)
            errors.append(e)
            bins[k] = min(bins.get(k, math.inf), e)
        # Bins with no faces message at all (the vision node starved on a loaded machine) are not
        # measured (a faces message without a face is measured and not centred); at least half must be, and of those ~centred_fraction centred.
        n_bins = int((t_end - t_held) / 0.5)
        measured = sum(1 for k in range(n_bins) if k in bins)
        good = sum(1 for k in range(n_bins) if bins.get(k, math.inf) < tol)
        walking = [m.activity for t, m in self.status.all[n:] if t_arrive + walk_start <= t <= t_end]
        report("detect_face: found %.1f s after alice arrived; hold phase %.1f s (walk 0.4 m sideways from %.0f s): "
               "centred within %.0f deg in %d of %d measured half-second bins (%.0f %%; %d bins in all); "
               "error median %.1f, p90 %.1f, "
               "max %.1f deg over %d face messages; body turned %.0f deg; activities while walking: %s"
               % (t_held - t_arrive, t_end - t_held, walk_start, tol / DEG, good, measured,
                  100.0 * good / max(measured, 1), n_bins,
                  percentile(errors, 0.5) / DEG, percentile(errors, 0.9) / DEG, max(errors or [0]) / DEG,
                  len(errors), abs(wrap(th1 - th0)) / DEG, sorted(set(walking))))
        self.assertGreaterEqual(measured, 0.5 * n_bins, "faces came in fewer than half the bins")
        self.assertGreaterEqual(good, fraction * measured, "the face was not held centred")
        self.assertGreater(abs(wrap(th1 - th0)), 5 * DEG, "the body never turned after the walking person")
        self.assertEqual(self.status.msg.activity, "holding_face", "the face is not held at the end of the walk")

        # She goes: a scan again, and face_lost.
        n = self.status.count
        t_gone = time.time()
        self.present.publish(String(data=""))
        scanning = wait_for(lambda: [t for t, m in self.status.all[n:] if m.activity == "scanning_for_face"], 5)
        self.assertTrue(scanning, "no scan after the face went")
        yaws = []
        end = time.time() + 6.0
        while time.time() < end:
            time.sleep(0.05)
            yaws.append(self.joints.msg.position[2])
        lost = wait_for(lambda: [t for t, m in self.status.all[n:] if m.last_outcome == "face_lost"], 4)
        report("face gone: scanning after %.2f s; in 6 s the head swept %.1f deg of yaw; face_lost %s"
               % (scanning[0] - t_gone, (max(yaws) - min(yaws)) / DEG,
                  "after %.1f s" % (lost[0] - t_gone) if lost else "not reported"))
        self.assertGreater(max(yaws) - min(yaws), 0.5, "the head did not scan")
        self.assertTrue(lost, "face_lost was not reported")

    def test_2_the_ball_ends_centred_at_the_approach_distance(self):
        want = rospy.get_param("~approach_distance")
        n_odom = self.odom.count
        self.teleport.publish(Pose2D(0.3, 0.0, 0.0))

        def there():
            # Odometry from after the teleport shows the robot there (it may be turning in place).
            return self.odom.count > n_odom and math.hypot(self.pose()[0] - 0.3, self.pose()[1]) < 0.02

        self.assertTrue(wait_for(there, 5), "the teleport to (0.3, 0) did not show on odometry: %s" % (self.pose(),))
        n = self.act("track_ball")
        t0 = time.time()
        reached = wait_for(lambda: [t for t, m in self.status.all[n:] if m.last_outcome == "ball_reached"], 40)
        self.assertTrue(reached, "no ball_reached within 40 s")
        time.sleep(1.5)
        t1 = time.time()
        seen = [m for t, m in self.ball.all if t > t1 - 1.0 and m.seen]
        self.assertTrue(seen, "the vision node has not seen the ball in the last second")
        ranges = sorted(m.range for m in seen)
        bearings = sorted(abs(head_relative(m.camera, m.bearing)) for m in seen)
        bx, by = self.world_ball.msg.data
        # The truth over the same second (medians: the head and body keep making small corrections).
        poses = [m.pose.pose for t, m in self.odom.all if t > t1 - 1.0]
        x = sorted(p.position.x for p in poses)[len(poses) // 2]
        y = sorted(p.position.y for p in poses)[len(poses) // 2]
        th = sorted(yaw(p.orientation) for p in poses)[len(poses) // 2]
        heads = sorted(m.position[2] for t, m in self.joints.all if t > t1 - 1.0)
        head = heads[len(heads) // 2]
        cx, cy = x + CAMERA_FORWARD * math.cos(th), y + CAMERA_FORWARD * math.sin(th)
        floor = math.hypot(bx - cx, by - cy)
        slant = math.hypot(floor, CAMERA_HEIGHT - BALL_RADIUS)
        truth_bearing = wrap(math.atan2(by - cy, bx - cx) - th - head)
        report("track_ball through the cameras: ball_reached after %.1f s; vision range median %.3f m (set %.2f), "
               "off the head's axis median %.1f deg; truth: %.3f m slant (%.3f m along the floor), %.1f deg off "
               "the head's axis, head yaw %.1f deg" % (reached[0] - t0, ranges[len(ranges) // 2], want,
                                                       bearings[len(bearings) // 2] / DEG, slant, floor,
                                                       truth_bearing / DEG, head / DEG))
        self.assertLess(abs(ranges[len(ranges) // 2] - want), 0.06)
        self.assertLess(abs(slant - want), 0.06)
        self.assertLess(bearings[len(bearings) // 2], 8 * DEG, "the ball is not centred in the head's view")
        self.assertLess(abs(truth_bearing), 8 * DEG, "the head is not on the ball")

    def test_3_motor_noise_alone_makes_no_sound(self):
        # The motors flag flips with every jump of the head (the noise decays 0.08 s later), so the
        # premise is the run's loud moments against its quiet floor, and that the motors ran at all.
        levels = [(m.motors, (m.mean_abs[0] + m.mean_abs[1]) / 2.0) for _, m in self.level.all]
        self.assertTrue([1 for on, _ in levels if on], "audio_level never said the motors ran")
        loud, quiet = percentile([v for _, v in levels], 0.9), percentile([v for _, v in levels], 0.1)
        sounds = [m for _, m in self.sound.all]
        report("motor noise: ears' mean |x| p90 %.5f vs p10 %.5f over the run (%.1f dB); "
               "%d sound events in %.0f s with no sound source (%d audio_level messages)"
               % (loud, quiet, 20 * math.log10(loud / quiet), len(sounds), time.time() - self.t_start, len(levels)))
        self.assertGreater(loud, 2.0 * quiet, "the mock's motors are not loud: the premise is missing")
        self.assertEqual(len(sounds), 0, "the robot's own motor noise was heard as a sound: %s" % sounds[:3])


if __name__ == "__main__":
    rospy.init_node("face_tracking_check")
    rostest.rosrun("miro_rl", "face_tracking", FaceTracking)
