#!/usr/bin/python3
"""The soak (issue 8, item 7): the whole suite against the mock for a long run at a high battery
time scale, with faults injected at random moments from a seed, and a check after each one that
the suite recovered. Run it through scripts/soak.sh (which sets up the ROS environment).

Faults (drawn from shuffled bags, so each kind comes about equally often):
  master  kill -9 of the roscore this script started (rosmaster and rosout), a pause of 0-5 s
          with no master, then a new roscore on the same port;
  kill    kill -9 of a random node of the suite: its worker (the ROS node proper) or its supervisor
          (the process roslaunch started), which takes its worker with it;
  burst   bursts of bad input: NaN/absurd battery voltages, undefined touch bits and a touch flood,
          malformed person ids, garbage energy decisions and engagement actions, bad camera frames.
After each fault: every node registered again (with a new pid after a kill, the same pids after a
burst: bad input must not crash anything), and data flowing end to end (energy status with a
changing voltage, engagement status, the bridge's motion state, behaviour status and cmd_vel, the
mock's summary, hearing's audio level, vision's status and the cameras), within --bound seconds;
after a burst the nodes' refusal counters rose by what was sent.
At the end: every table file loads (miro-rl inspect), no table went missing, no table's counters
went backwards (a table lost and started again would), the energy learner's counters did not fall
below what it had saved before a kill -9, and the RSS of every node (worker and supervisor,
sampled every --rss-period s) is flat. Prints a summary table; exit 1 on any failure, 130 on
Ctrl-C. Kills only processes it started (checked by process group before every kill)."""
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

from soak_checks import SoakChecks
from soak_faults import SoakFaults
from soak_util import *  # noqa: F401,F403


class Soak(SoakFaults, SoakChecks):
    def __init__(self, a):
        self.a = a
        self.here = os.path.dirname(os.path.abspath(__file__))
        self.prefix = os.environ["MIRO_RL_PREFIX"]
        self.cli = os.path.join(self.prefix, "bin", "miro-rl")
        self.rng = random.Random(a.seed)
        self.dir = a.dir or tempfile.mkdtemp(prefix="miro_rl_soak_")
        os.makedirs(self.dir, exist_ok=True)
        self.data = os.path.join(self.dir, "data")
        os.makedirs(self.data, exist_ok=True)
        self.master_uri = "http://localhost:%d" % a.port
        self.env = dict(os.environ, ROS_MASTER_URI=self.master_uri, ROS_HOME=os.path.join(self.dir, "ros_home"),
                        PYENV_VERSION="system")
        self.env.setdefault("ROS_HOSTNAME", "localhost")
        os.makedirs(self.env["ROS_HOME"], exist_ok=True)
        self.nodes = ["battery_learner", "engagement_learner", "hearing", "miro_bridge", "mock_miro"]
        if a.vision:
            self.nodes += ["vision", "mock_cameras"]
        self.names = ["/%s/%s" % (a.robot, n) for n in self.nodes]
        self.flows = FLOW_LEARNERS + FLOW_BRIDGE + FLOW_OTHERS + (FLOW_VISION if a.vision else [])
        self.core = self.launch = self.probe = None
        self.pids = {}  # node -> last worker pid seen
        self.supervisors = set()  # every supervisor pid seen (children of our roslaunch)
        self.rss = {n: [] for n in self.nodes}  # (t, worker pid, worker kB, supervisor pid, supervisor kB)
        self.faults = []  # dicts: kind, detail, t, recovered, seconds, problem
        self.failures = []
        self.tables_seen = {}  # file -> list of (t, counters)
        self.energy_checks = []
        self.energy_history = []  # (arrival, episodes) of the battery learner's statuses
        self.hours_done = 0.0  # simulated battery hours of mock instances that ended
        self.hours_last = 0.0
        self.flat = 0.0
        self.falls = 0
        self.last_rss = 0.0
        self.last_tables = 0.0
        self.t_start = None

    # ---- processes
    def start_core(self):
        self.core = Group("roscore", ["roscore", "-p", str(self.a.port)], os.path.join(self.dir, "roscore.log"),
                          self.env)
        end = time.time() + 30
        while time.time() < end:
            if master_up(self.master_uri):
                return time.time()
            if self.core.p.poll() is not None:
                break
            time.sleep(0.1)
        raise RuntimeError("the roscore on port %d did not answer (see %s/roscore.log)" % (self.a.port, self.dir))

    def start_probe(self):
        if self.probe:
            self.probe.stop()
        self.probe = Probe(self.here, self.a.robot, self.a.vision, os.path.join(self.dir, "probe.log"), self.env)

    def start_launch(self):
        pers = ["persona_fast_alice.yaml", "persona_fast_bob.yaml"] + (["persona_fast_carol.yaml"] if self.a.vision else [])
        tests = os.path.join(self.prefix, "share", "miro_rl", "tests")
        args = ["robot:=" + self.a.robot, "vision:=" + ("true" if self.a.vision else "false"),
                "battery_time_scale:=%g" % self.a.time_scale, "data_dir:=" + self.data, "seed:=%d" % self.a.seed,
                "learn_online:=true", "save_period:=%g" % self.a.save_period, "output:=log",
                "respawn_delay:=%g" % self.a.respawn_delay,
                "engagement_config:=" + os.path.join(tests, "engagement_fast.yaml"),
                "personas:=[%s]" % ", ".join(os.path.join(tests, p) for p in pers)]
        if self.a.vision:
            args.append("gallery:=" + os.path.join(self.data, "gallery.yaml"))
        self.launch = Group("roslaunch", ["roslaunch", "miro_rl", "mock.launch"] + args,
                            os.path.join(self.dir, "roslaunch.log"), self.env)

    def enroll(self):
        imgs = self.env.get("MIRO_RL_TEST_IMAGES", "")
        g = os.path.join(self.data, "gallery.yaml")
        for pid, img in [("alice", "obama.jpg"), ("bob", "biden.jpg")]:
            r = subprocess.run([self.cli, "face", "enroll", "--gallery", g, "--id", pid, os.path.join(imgs, img)],
                               capture_output=True, text=True, env=self.env)
            if r.returncode != 0:
                raise RuntimeError("face enroll %s failed: %s" % (pid, r.stderr.strip()))
        with open(g, "rb") as f:
            self.gallery = f.read()

    def ours(self, pid):
        """True if `pid` is a supervisor our roslaunch started (its child) or a worker whose parent is
        one. (roslaunch gives every node a process group of its own, and so does a supervisor to its
        worker: the process tree, not the group, says what is ours.)"""
        s = proc_stat(pid)
        if not s or not self.launch:
            return False
        if s[1] == self.launch.p.pid:
            self.supervisors.add(pid)
            return True
        p = proc_stat(s[1])
        if p is not None and p[1] == self.launch.p.pid:
            self.supervisors.add(s[1])
            return True
        return False

    def core_pids(self):
        """rosmaster's and rosout's pids, when they are children of our roscore (roslaunch, which
        roscore is, starts them in sessions of their own: killing roscore's group misses them)."""
        out = []
        try:
            code, _, pid = master_proxy(self.master_uri).getPid(CALLER)
            if code == 1:
                out.append(pid)
        except Exception:
            pass
        pid = node_pid(self.master_uri, "/rosout")
        if pid:
            out.append(pid)
        return [p for p in out if (proc_stat(p) or (0, 0))[1] == self.core.p.pid]

    def kill_core(self, sig, grace):
        pids = self.core_pids()
        if sig == signal.SIGKILL:
            for p in pids:
                os.kill(p, signal.SIGKILL)
            self.core.signal(signal.SIGKILL)
            self.core.p.wait(10)
            self.core.out.close()
        else:
            self.core.stop(grace)
        for p in pids:
            if alive(p):
                os.kill(p, signal.SIGKILL)

    # ---- sampling
    def sample(self, now, force=False):
        topics = self.probe.topics() if self.probe else {}
        v = topics.get("vision/status")
        if v and "frames" in v:
            self.vision_last = (v["frames"], v["processed"])
        s = topics.get("mock/summary", {}).get("summary")
        if s:
            h = s.get("battery_hours", 0.0)
            if h + 1e-9 < self.hours_last:  # a new mock instance: its battery starts again
                self.hours_done += self.hours_last
            self.hours_last = h
            self.flat = max(self.flat, s.get("flat_seconds", 0.0))
        if force or now - self.last_rss >= self.a.rss_period:
            self.last_rss = now
            for n, name in zip(self.nodes, self.names):
                pid = node_pid(self.master_uri, name)
                if pid and self.ours(pid):
                    self.pids[n] = pid
                pid = self.pids.get(n)
                if pid and alive(pid):
                    st = proc_stat(pid)
                    sup = st[1] if st else None
                    self.rss[n].append((now, pid, rss_kb(pid), sup, rss_kb(sup) if sup else None))
        if force or now - self.last_tables >= self.a.table_period:
            self.last_tables = now
            for f, c in inspect_tables(self.cli, self.data).items():
                self.tables_seen.setdefault(f, []).append((now, c))

    def wait_recovered(self, since, what, old_pids=None, same_pids=None, extra=None, bound=None):
        """Polls until every node is registered (a new pid for those in `old_pids`, the same for
        `same_pids`) and data flows since `since`, and `extra()` returns no problem; returns
        (seconds after `since`, None) or (None, what was still missing after --bound s)."""
        end = since + (bound or self.a.bound)
        problem = None
        while True:
            now = time.time()
            self.sample(now)
            problem = []
            for n, name in zip(self.nodes, self.names):
                pid = node_pid(self.master_uri, name)
                if not pid:
                    problem.append(n + " not registered")
                elif old_pids and n in old_pids and pid == old_pids[n]:
                    problem.append(n + " still the old pid %d" % pid)
                elif same_pids and n in same_pids and pid != same_pids[n]:
                    # Stays a problem until the bound: a node that crashed on bad input is a failure.
                    problem.append("%s restarted (pid %s -> %d): it crashed" % (n, same_pids[n], pid))
            problem += missing_flow(self.probe.topics(), since, self.flows)
            if extra:
                problem += extra()
            if not problem:
                return now - since, None
            if now > end:
                return None, "; ".join(problem)
            time.sleep(0.25)

    # ---- faults
    def run(self):
        a = self.a
        log("run folder %s; seed %d; %g min; battery x%g; vision %s; port %d"
            % (self.dir, a.seed, a.minutes, a.time_scale, "on" if a.vision else "off", a.port))
        if master_up(self.master_uri):
            raise RuntimeError("a master already answers on port %d: use another --port" % a.port)
        if a.vision:
            self.enroll()
        self.start_core()
        self.start_launch()
        self.start_probe()
        t0 = time.time()
        # The start gets a longer bound: the energy table is trained, the face models load.
        secs, problem = self.wait_recovered(t0, "start", bound=max(120.0, a.bound))
        if problem:
            raise RuntimeError("the suite did not come up within %.0f s: %s" % (max(120.0, a.bound), problem))
        log("suite up in %.1f s" % secs)
        self.idle(a.warmup)
        self.sample(time.time(), force=True)
        self.t_start = time.time()
        end = self.t_start + a.minutes * 60
        bag = []
        next_fault = time.time() + self.rng.uniform(*a.gap)
        while time.time() < end:
            if time.time() < next_fault:
                self.idle(min(1.0, next_fault - time.time()))
                continue
            if not bag:
                bag = ["master", "kill", "burst"]
                self.rng.shuffle(bag)
            kind = bag.pop()
            t = time.time()
            log("fault %d: %s" % (len(self.faults) + 1, kind))
            r = getattr(self, "fault_" + kind)()
            r.update(kind=kind, t=t - self.t_start)
            self.faults.append(r)
            if r["problem"]:
                log("  NOT recovered within %.0f s: %s" % (a.bound, r["problem"]))
                self.failures.append("%s (%s) at %.0f s not recovered: %s" % (kind, r["detail"], r["t"], r["problem"]))
                # Give the suite a last chance before going on, so that one failure does not cascade.
                self.wait_recovered(time.time(), "after a failure")
            else:
                log("  recovered in %.2f s (%s)" % (r["seconds"], r["detail"]))
            next_fault = time.time() + self.rng.uniform(*a.gap)
        self.idle(a.save_period + 3)  # the last periodic saves after the last fault
        self.sample(time.time(), force=True)
        self.t_end = time.time()

    def shutdown(self):
        if self.launch:
            self.launch.stop(30)  # SIGINT: learners save on the way out
        if self.probe:
            self.probe.stop()
        # Supervisors roslaunch did not stop (it was SIGKILLed after its grace): their workers die with them.
        for pid in sorted(self.supervisors):
            if self.launch and alive(pid) and (proc_stat(pid) or (0, 0))[1] in (self.launch.p.pid, 1):
                try:
                    with open("/proc/%d/cmdline" % pid, "rb") as f:
                        mine = f.read().startswith(os.path.join(self.prefix, "lib").encode())
                except OSError:
                    mine = False
                if mine:
                    log("supervisor %d outlived roslaunch: SIGKILL" % pid)
                    os.kill(pid, signal.SIGKILL)
        if self.core:
            self.kill_core(signal.SIGINT, 10)

    # ---- the verdict
def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=30.0, help="duration of the fault phase (default 30)")
    p.add_argument("--seed", type=int, default=1, help="seed of the fault schedule and of the suite (default 1)")
    p.add_argument("--port", type=int, default=0, help="ROS master port (default: a free one)")
    p.add_argument("--time-scale", type=float, default=300.0,
                   help="battery seconds per real second (default 300: 30 min = 150 battery hours)")
    p.add_argument("--vision", dest="vision", action="store_true", default=True)
    p.add_argument("--no-vision", dest="vision", action="store_false",
                   help="no cameras or vision node (the mock publishes person itself)")
    p.add_argument("--gap", type=float, nargs=2, default=None, metavar=("MIN", "MAX"),
                   help="seconds between the recovery of one fault and the next (default 30 90; 8 15 under 10 min)")
    p.add_argument("--bound", type=float, default=30.0, help="seconds a fault has to be recovered in (default 30)")
    p.add_argument("--save-period", type=float, default=10.0, help="the learners' save_period (default 10 s)")
    p.add_argument("--respawn-delay", type=float, default=2.0)
    p.add_argument("--master-down", type=float, default=5.0,
                   help="a restarted master comes back 0 to this many s after the kill, plus its start (default 5)")
    p.add_argument("--warmup", type=float, default=10.0, help="seconds of quiet after the suite is up (default 10)")
    p.add_argument("--rss-period", type=float, default=10.0)
    p.add_argument("--rss-warmup", type=float, default=30.0, help="age before a worker's RSS counts (default 30 s)")
    p.add_argument("--rss-tol-mb", type=float, default=3.0, help="RSS growth allowed: the larger of this (default 3 MB) and --rss-tol-pct")
    p.add_argument("--rss-tol-pct", type=float, default=10.0, help="percent of the start (default 10)")
    p.add_argument("--table-period", type=float, default=10.0)
    p.add_argument("--robot", default="miro")
    p.add_argument("--dir", default=None, help="run folder (default: a new one under /tmp)")
    p.add_argument("--keep", action="store_true", help="keep the run folder after a pass")
    a = p.parse_args()
    if a.gap is None:
        a.gap = (30.0, 90.0) if a.minutes >= 10 else (8.0, 15.0)
    if a.port == 0:
        import socket
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            a.port = s.getsockname()[1]
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    soak = Soak(a)
    interrupted = None
    try:
        soak.run()
    except Stop as e:
        interrupted = soak.interrupted = str(e)
    except RuntimeError as e:
        soak.failures.append(str(e))
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the shutdown itself is not interrupted
        log("stopping the suite")
        soak.shutdown()
    try:
        soak.final_checks()
    except Exception as e:
        soak.failures.append("final checks: %r" % e)
    soak.report(interrupted)
    if not soak.failures and not interrupted and not a.keep and not a.dir:
        shutil.rmtree(soak.dir, ignore_errors=True)
    sys.exit(1 if soak.failures else (130 if interrupted else 0))


if __name__ == "__main__":
    main()
