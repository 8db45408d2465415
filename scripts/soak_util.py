"""The soak's helpers (scripts/soak.py): logging, processes and their groups, the master, the probe
child (scripts/soak_probe.py), data-flow and table checks."""
import argparse
import json
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client

CALLER = "/soak"


def log(msg):
    sys.stderr.write("[soak %s] %s\n" % (time.strftime("%H:%M:%S"), msg))
    sys.stderr.flush()


class Stop(BaseException):  # not an Exception: the `except Exception` round XML-RPC calls must not catch it
    pass


def on_signal(sig, frame):
    raise Stop("signal %d" % sig)


# ---------------------------------------------------------------- processes

def proc_stat(pid):
    """(state, ppid, pgid) of a process, or None."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            rest = f.read().rsplit(")", 1)[1].split()
        return rest[0], int(rest[1]), int(rest[2])
    except (OSError, IndexError, ValueError):
        return None


def alive(pid):
    s = proc_stat(pid)
    return s is not None and s[0] != "Z"


def rss_kb(pid):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return None


class Group:
    """A child process in its own session (so a Ctrl-C on the terminal reaches only this script,
    which stops the children in order) and what it wrote."""

    def __init__(self, name, argv, logfile, env, stdin=None, stdout=None):
        self.name = name
        self.out = open(logfile, "ab")
        self.p = subprocess.Popen(argv, stdin=stdin, stdout=stdout or self.out, stderr=self.out, env=env,
                                  start_new_session=True)
        self.pgid = self.p.pid

    def signal(self, sig):
        try:
            os.killpg(self.pgid, sig)
        except ProcessLookupError:
            pass

    def stop(self, grace):
        """SIGINT to the group, SIGKILL after `grace` s."""
        if self.p.poll() is None:
            self.signal(signal.SIGINT)
            try:
                self.p.wait(grace)
            except subprocess.TimeoutExpired:
                log("%s did not stop within %.0f s of SIGINT: SIGKILL" % (self.name, grace))
        self.signal(signal.SIGKILL)
        try:
            self.p.wait(5)
        except subprocess.TimeoutExpired:
            pass
        self.out.close()


# ---------------------------------------------------------------- the graph

def master_proxy(uri):
    return xmlrpc.client.ServerProxy(uri, allow_none=True)


def master_up(uri):
    try:
        code, _, _ = master_proxy(uri).getPid(CALLER)
        return code == 1
    except Exception:
        return False


class Timeout(xmlrpc.client.Transport):
    def make_connection(self, host):
        c = super().make_connection(host)
        c.timeout = 2.0
        return c


def node_pid(master_uri, name):
    """The worker pid the node's slave API reports, or None while it is not registered/answering."""
    try:
        code, _, uri = xmlrpc.client.ServerProxy(master_uri, transport=Timeout()).lookupNode(CALLER, name)
        if code != 1:
            return None
        code, _, pid = xmlrpc.client.ServerProxy(uri, transport=Timeout()).getPid(CALLER)
        return pid if code == 1 else None
    except Exception:
        return None


class Probe:
    """scripts/soak_probe.py as a child: the latest snapshot of the topics, and bursts on demand."""

    def __init__(self, here, robot, vision, logfile, env):
        argv = ["/usr/bin/python3", os.path.join(here, "soak_probe.py"), robot] + (["--vision"] if vision else [])
        self.g = Group("probe", argv, logfile, env, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.snap = None
        self.replies = []
        self.cv = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.g.p.stdout:
            try:
                obj = json.loads(line)
            except ValueError:
                continue
            with self.cv:
                if "topics" in obj:
                    self.snap = obj
                else:
                    self.replies.append(obj)
                self.cv.notify_all()

    def topics(self):
        with self.cv:
            return self.snap["topics"] if self.snap else {}

    def burst(self, kind, timeout=30.0):
        with self.cv:
            self.replies = []
        try:
            self.g.p.stdin.write(("burst %s\n" % kind).encode())
            self.g.p.stdin.flush()
        except OSError as e:
            return {"burst": kind, "error": "probe gone: %s" % e}
        end = time.time() + timeout
        with self.cv:
            while not self.replies and time.time() < end:
                self.cv.wait(0.5)
            return self.replies[0] if self.replies else {"burst": kind, "error": "no answer from the probe"}

    def stop(self):
        try:
            self.g.p.stdin.close()
        except OSError:
            pass
        self.g.stop(3)


# ---------------------------------------------------------------- checks

FLOW_LEARNERS = ["energy/status", "engagement/status"]
FLOW_BRIDGE = ["battery_voltage", "motion_state", "behaviour/status", "control/cmd_vel"]
FLOW_OTHERS = ["mock/summary", "audio_level"]
FLOW_VISION = ["vision/status", "sensors/caml/compressed"]


def missing_flow(topics, since, flows):
    """What is not yet flowing since `since`: at least two messages arrived after it (and, for
    stamped ones, stamped after it), and the energy status's voltage changed after it (the
    battery chain mock -> bridge -> learner works)."""
    out = []
    for name in flows:
        t = topics.get(name)
        if not t or sum(1 for a in t["arrivals"] if a > since) < 2:
            out.append(name)
        elif t["stamps"] and sum(1 for s in t["stamps"] if s > since - 0.5) < 2:
            out.append(name + " (stale stamps)")
    e = topics.get("energy/status")
    if "energy/status" in flows and (not e or e.get("voltage_changed", 0) <= since):
        out.append("energy/status voltage")
    return out


def linear_slope(points):
    n = len(points)
    mx = sum(p[0] for p in points) / n
    my = sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points)
    return sum((p[0] - mx) * (p[1] - my) for p in points) / sxx if sxx > 0 else 0.0


def inspect_tables(cli, data_dir):
    """{file: {"episodes": e, "steps": s} or {"error": text}} for every table file in data_dir."""
    out = {}
    try:
        names = sorted(os.listdir(data_dir))
    except OSError:
        return out
    for f in names:
        if not f.endswith(".yaml") or f == "gallery.yaml" or not (f == "energy.yaml" or f.startswith("engagement_")):
            continue
        path = os.path.join(data_dir, f)
        r = subprocess.run([cli, "inspect", path, "--json"], capture_output=True, text=True)
        if r.returncode != 0:
            out[f] = {"error": (r.stderr or r.stdout).strip()[-300:]}
            continue
        try:
            j = json.loads(r.stdout)
            out[f] = {"episodes": j.get("episodes") or 0, "steps": j.get("steps") or 0}
        except ValueError as e:
            out[f] = {"error": "inspect printed no JSON: %s" % e}
    return out


# ---------------------------------------------------------------- the soak
