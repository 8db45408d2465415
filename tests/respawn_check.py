#!/usr/bin/python3
"""kill -9 of a node under roslaunch's respawn: first the worker process (the node proper: the pid
its slave API reports), then its supervisor (the worker's parent, the process roslaunch started).
Each time the node must register again, with a new pid, and publish its status again; the figure
is the time from the kill to the new status."""
import os
import signal
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import rostest
from miro_rl_msgs.msg import EnergyStatus

from helpers import report, wait_for


def node_pid(master, name):
    """The pid the node's slave API reports, or None while it is not registered or not answering."""
    try:
        code, _, uri = master.lookupNode("/respawn_check", name)
        if code != 1:
            return None
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/respawn_check")
        return pid if code == 1 else None
    except Exception:
        return None


def parent_of(pid):
    with open("/proc/%d/stat" % pid) as f:
        return int(f.read().rsplit(")", 1)[1].split()[1])


def alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


class Respawn(unittest.TestCase):
    def test_respawn(self):
        rospy.init_node("respawn_check")
        name = rospy.get_param("~node")
        delay = rospy.get_param("~respawn_delay")
        master = xmlrpc.client.ServerProxy(rosgraph.get_master_uri())
        stamps = []
        rospy.Subscriber(rospy.get_param("~status"), EnergyStatus, lambda m: stamps.append(time.time()))
        pid = wait_for(lambda: node_pid(master, name), 60)
        self.assertTrue(pid, "%s never registered" % name)
        self.assertTrue(wait_for(lambda: stamps, 30), "no status from %s" % name)
        for what in ["worker", "supervisor"]:
            victim = pid if what == "worker" else parent_of(pid)
            self.assertTrue(alive(victim), "the %s of %s (pid %d) is not running" % (what, name, victim))
            t_kill = time.time()
            os.kill(victim, signal.SIGKILL)
            self.assertTrue(wait_for(lambda: not alive(pid), 10), "the worker %d outlived the kill of its %s" % (pid, what))
            new = wait_for(lambda: (node_pid(master, name) or pid) != pid and node_pid(master, name), 30)
            self.assertTrue(new, "%s was not respawned within 30 s of kill -9 of its %s" % (name, what))
            self.assertTrue(wait_for(lambda: stamps[-1] > t_kill + delay, 30), "no status after the respawn")
            first = min(t for t in stamps if t > t_kill)
            report("respawn: kill -9 of the %s of %s: a new status %.2f s later (respawn_delay %.1f s), pid %d -> %d"
                   % (what, name, first - t_kill, delay, pid, new))
            self.assertGreaterEqual(first - t_kill, delay * 0.9, "respawned before its respawn_delay")
            pid = new


if __name__ == "__main__":
    rostest.rosrun("miro_rl", "respawn", Respawn)
