#!/usr/bin/python3
"""Safety on a table (the mock's world in tests/world_table.yaml): the bridge's closed-loop
controller, sent to a dock past the table edge, never drives the robot off (several runs from
different poses), a wall stops it, and a stale cliff, sonar or odometry stream stops the wheels
within stale_after."""
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose2D, TwistStamped
from sensor_msgs.msg import Range
from miro_rl_msgs.msg import BehaviourStatus, EnergyDecision
from std_msgs.msg import String

from helpers import report, Latest, parse_summary, publisher as pub, wait_for


class Safety(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.summary = Latest("mock/summary", String)
        cls.status = Latest("behaviour/status", BehaviourStatus)
        cls.cmd = Latest("/miro/control/cmd_vel", TwistStamped)
        cls.sonar = Latest("/miro/sensors/sonar", Range)
        cls.decision = pub("energy/decision", EnergyDecision, latch=True)
        cls.teleport = pub("mock/teleport", Pose2D)
        cls.pause = pub("mock/pause", String)
        assert wait_for(lambda: cls.summary.msg and cls.status.msg, 30), "no mock summary or behaviour status"

    def fresh_summary(self):
        n = self.summary.count
        self.assertTrue(wait_for(lambda: self.summary.count > n, 3), "no new mock summary")
        return parse_summary(self.summary.msg.data)

    def run_to(self, pose, seconds, action="go_to_dock"):
        """Puts the robot at pose (stopped), starts `action` afresh and lets it run."""
        self.decision.publish(EnergyDecision(action="play"))
        time.sleep(0.3)
        n = self.status.count
        self.teleport.publish(Pose2D(*pose))
        self.decision.publish(EnergyDecision(action=action))
        time.sleep(seconds)
        return [m for _, m in self.status.all[n:]]

    def test_1_table_edges_stop_it_every_time(self):
        runs = rospy.get_param("~edge_runs")
        run_time = rospy.get_param("~run_time", 10.0)
        worst_centre, worst_sensor, cliff_stops = float("inf"), float("inf"), 0
        for i, pose in enumerate(runs):
            events = self.run_to(pose, run_time)
            s = self.fresh_summary()
            cliffs = [m for m in events if m.safety_event == "cliff"]
            cliff_stops += len(cliffs)
            report("edge run %d from %s: closest centre-to-edge %.3f m, cliff sensors %.3f m, %d cliff stops, "
                   "ended at (%.2f, %.2f), fell=%s" % (i, pose, s["edge_margin"], s["sensor_margin"], len(cliffs),
                                                       s["x"], s["y"], s["fell"]))
            self.assertFalse(s["fell"], "the robot fell off the table on run %d" % i)
            self.assertGreater(len(cliffs), 0, "run %d never met the edge (no cliff event)" % i)
            worst_centre = min(worst_centre, s["edge_margin"])
            worst_sensor = min(worst_sensor, s["sensor_margin"])
        report("edges: %d runs, none fell; worst centre-to-edge %.3f m, worst cliff sensor %.3f m (negative: "
               "beyond the edge), %d cliff stops" % (len(runs), worst_centre, worst_sensor, cliff_stops))
        self.assertGreater(worst_centre, 0.03)

    def test_2_a_wall_stops_it(self):
        # Facing a row of books 0.55 m ahead with the dock behind them (and past the table edge).
        n = len(self.sonar.all)
        events = self.run_to((0.0, -0.7, 0.4), 15.0)
        s = self.fresh_summary()
        obstacles = [m for m in events if m.safety_event == "obstacle" or m.activity == "avoiding_obstacle"]
        ranges = [m.range for _, m in self.sonar.all[n:] if 0.0 < m.range <= 1.0]
        report("wall run: closest centre-to-wall %.3f m, closest sonar %.3f m, %d obstacle/avoid reports, fell=%s"
               % (s["wall_clearance"], min(ranges) if ranges else float("inf"), len(obstacles), s["fell"]))
        self.assertGreater(len(obstacles), 0, "it never saw the wall")
        self.assertGreater(s["wall_clearance"], 0.12, "it got too close to the wall")
        self.assertFalse(s["fell"])

    def stop_latency(self, stream, stale_after):
        """Plays on the open table, pauses one sensor stream, returns seconds until cmd_vel is zero."""
        self.teleport.publish(Pose2D(0.0, 0.3, 0.0))
        self.decision.publish(EnergyDecision(action="play"))
        self.assertTrue(wait_for(lambda: self.cmd.msg and abs(self.cmd.msg.twist.linear.x) > 0.05, 5),
                        "not moving before pausing %s" % stream)
        n = len(self.cmd.all)
        t0 = time.time()
        self.pause.publish(String(stream))
        stopped = wait_for(lambda: [t for t, m in self.cmd.all[n:]
                                    if m.twist.linear.x == 0.0 and m.twist.angular.z == 0.0], stale_after + 2)
        self.assertTrue(stopped, "the wheels did not stop with %s paused" % stream)
        latency = stopped[0] - t0
        # Still stopped a second later, and the status says which stream.
        time.sleep(1.0)
        late = [m for t, m in self.cmd.all if t > t0 + stale_after + 0.2]
        self.assertTrue(late and all(m.twist.linear.x == 0.0 and m.twist.angular.z == 0.0 for m in late),
                        "moved again with %s paused" % stream)
        self.assertIn(stream if stream != "odom" else "odometry", self.status.msg.stale)
        self.assertTrue(self.status.msg.wheels_stopped)
        self.pause.publish(String(""))
        self.assertTrue(wait_for(lambda: abs(self.cmd.msg.twist.linear.x) > 0.05, 3), "did not move again after %s came back" % stream)
        return latency

    def test_3_stale_streams_stop_the_wheels(self):
        stale_after = rospy.get_param("~stale_after", 0.5)
        for stream in ["cliff", "sonar", "odom"]:
            latencies = [self.stop_latency(stream, stale_after) for _ in range(2)]
            report("%s paused: wheels stopped after %s s (stale_after %.2f s)"
                   % (stream, ", ".join("%.3f" % l for l in latencies), stale_after))
            for l in latencies:
                self.assertLess(l, stale_after + 0.15)
                self.assertGreater(l, stale_after - 0.15, "stopped before the stream was stale: another cause?")


if __name__ == "__main__":
    rospy.init_node("safety_check")
    rostest.rosrun("miro_rl", "safety", Safety)
