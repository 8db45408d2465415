"""Shared bits of the rostest nodes: waiting on topics, publishing, parsing the mock's summary, the
robot's pose and heading, and sending engagement actions as the engagement learner would."""
import math
import os
import sys
import time

import rospy
from miro_rl_msgs.msg import BehaviourStatus, EngagementAction
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

DEG = math.pi / 180.0


def report(line):
    """A figure for the reader: rostest keeps a test node's stdout only in its XML, so it goes
    to stderr and, when scripts/test.sh sets MIRO_RL_TEST_REPORT, to that file as well."""
    sys.stderr.write(line + "\n")
    path = os.environ.get("MIRO_RL_TEST_REPORT")
    if path:
        with open(path, "a") as f:
            f.write(line + "\n")


def wait_for(predicate, timeout, step=0.05):
    """Polls `predicate` until it is true or `timeout` seconds pass; returns its last value."""
    end = time.time() + timeout
    value = predicate()
    while not value and time.time() < end and not rospy.is_shutdown():
        time.sleep(step)
        value = predicate()
    return value


def publisher(topic, cls, queue_size=100, latch=False):
    """A publisher, once something subscribes to it (waits up to 10 s; the test fails later, on
    its own assertions, if nothing does)."""
    p = rospy.Publisher(topic, cls, queue_size=queue_size, latch=latch)
    wait_for(lambda: p.get_num_connections() > 0, 10)
    return p


def parse_summary(text):
    out = {}
    for kv in text.split():
        if "=" in kv:
            k, v = kv.split("=", 1)
            try:
                out[k] = float(v) if v not in ("true", "false") else v == "true"
            except ValueError:
                out[k] = v
    return out


class Latest:
    """Keeps the latest message of a topic, and how many came."""

    def __init__(self, topic, cls):
        self.msg = None
        self.count = 0
        self.all = []
        rospy.Subscriber(topic, cls, self._on)

    def _on(self, m):
        self.msg = m
        self.count += 1
        self.all.append((time.time(), m))


def wrap(a):
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def yaw(q):
    """The heading of a quaternion (rotation about z)."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def odom_pose(odom):
    """(x, y, heading) of an Odometry message."""
    p = odom.pose.pose
    return p.position.x, p.position.y, yaw(p.orientation)


class Actions:
    """Sends `engagement/action` (latched) with a rising seq, as the engagement learner does."""

    def __init__(self, status):
        self.status = status
        self.pub = publisher("engagement/action", EngagementAction, latch=True)
        self.seq = 0

    def send(self, action):
        """Sends `action`; returns how many statuses had come before it (to look at what came after)."""
        self.seq += 1
        n = self.status.count
        self.pub.publish(EngagementAction(seq=self.seq, action=action))
        return n


class Robot:
    """A mixin for the behaviour tests' classes: `watch_robot()` (in setUpClass) subscribes to the
    bridge's behaviour status and the robot's odometry and joints, and sets up `act` and `pose`."""

    @classmethod
    def watch_robot(cls):
        cls.status = Latest("behaviour/status", BehaviourStatus)
        cls.odom = Latest("/miro/sensors/odom", Odometry)
        cls.joints = Latest("/miro/sensors/kinematic_joints", JointState)
        cls.actions = Actions(cls.status)

    @classmethod
    def robot_ready(cls):
        return cls.status.msg and cls.odom.msg and cls.joints.msg

    def act(self, action):
        """Sends an engagement action; returns the status count before it."""
        return self.actions.send(action)

    def pose(self):
        """(x, y, heading) from the latest odometry."""
        return odom_pose(self.odom.msg)
