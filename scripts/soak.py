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

class Soak:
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
    def fault_master(self):
        # The learners save on the SIGINT their supervisor sends: nothing may be lost.
        before = [c for _, c in self.energy_history[-1:]]
        t_kill = time.time()
        self.kill_core(signal.SIGKILL, 0)
        end = time.time() + 10
        while master_up(self.master_uri):
            if time.time() > end:
                raise RuntimeError("the master still answers 10 s after kill -9: not ours?")
            time.sleep(0.05)
        pause = self.rng.uniform(0.0, self.a.master_down)
        self.idle(pause)
        t_up = self.start_core()
        self.start_probe()
        secs, problem = self.wait_recovered(t_up, "master restart", extra=lambda: self.energy_regressed(before, t_up))
        if before:
            self.energy_checks.append(not (problem and "episodes" in problem))
        return {"detail": "no master for %.1f s" % (t_up - t_kill), "seconds": secs, "problem": problem,
                "from_kill": None if secs is None else secs + t_up - t_kill}

    def fault_kill(self):
        node = self.rng.choice(self.nodes)
        target = self.rng.choice(["worker", "supervisor"])
        pid = node_pid(self.master_uri, "/%s/%s" % (self.a.robot, node))
        if not pid:
            return {"detail": node, "seconds": None, "problem": "%s not registered before the kill" % node}
        victim = pid if target == "worker" else proc_stat(pid)[1]
        if not self.ours(victim):
            return {"detail": node, "seconds": None, "problem": "pid %d is not one this soak started: not killed" % victim}
        before = self.energy_counters() if node == "battery_learner" else None
        t_kill = time.time()
        os.kill(victim, signal.SIGKILL)
        end = time.time() + 10
        while alive(pid) and time.time() < end:
            time.sleep(0.02)
        if alive(pid):
            self.failures.append("kill -9 of the %s of %s: the worker %d outlived it" % (target, node, pid))
        check = None
        if before is not None:
            check = lambda: self.energy_regressed(before, t_kill)
        secs, problem = self.wait_recovered(t_kill, "kill", old_pids={node: pid}, extra=check)
        if before:
            self.energy_checks.append(not (problem and "episodes" in problem))
        return {"detail": "%s %s" % (node, target), "node": node, "seconds": secs, "problem": problem}

    def energy_counters(self):
        """The episodes the battery learner had reported one save period (plus 2 s of slack) before
        now: at most one save period is lost, so it must come back with at least that many.
        (Episodes are saved in its table; its online update count is per process.)"""
        # The probe keeps only the latest status: remember a history here.
        return [c for t, c in self.energy_history if t <= time.time() - self.a.save_period - 2.0]

    def energy_regressed(self, before, t_kill):
        e = self.probe.topics().get("energy/status")
        if not before or not e or not e["arrivals"] or e["arrivals"][-1] <= t_kill + self.a.respawn_delay:
            return []
        want = max(before)
        have = e["episodes"]
        if have < want:
            return ["battery_learner came back with %d episodes, had %d (one save period before a kill, at a master"
                    " restart)" % (have, want)]
        return []

    def fault_burst(self):
        kinds = ["voltage", "touch", "person", "decision"] + (["frames"] if self.a.vision else [])
        self.rng.shuffle(kinds)
        same = {n: node_pid(self.master_uri, name) for n, name in zip(self.nodes, self.names)}
        t0 = self.probe.topics()
        base = {"rejected_readings": t0.get("energy/status", {}).get("rejected_readings", 0),
                "rejected_inputs": t0.get("engagement/status", {}).get("rejected_inputs", 0),
                "refused": t0.get("vision/status", {}).get("refused", 0)}
        sent = {}
        for k in kinds:
            r = self.probe.burst(k)
            if "error" in r:
                return {"detail": k, "seconds": None, "problem": "burst %s: %s" % (k, r["error"])}
            for topic, n in r["sent"].items():
                sent[topic] = sent.get(topic, 0) + n
        t_end = time.time()
        unconnected = [t for t, n in sent.items() if n == 0]
        # Refused for certain: every bad voltage, id and frame; of the touch kinds "", "tickle" and the
        # 500-letter one; of the decisions "garbage", "" and "resume" (twice each).
        want = {"rejected_readings": sent.get("battery_voltage", 0),
                "rejected_inputs": sent.get("person", 0) + (3 if sent.get("touch") else 0)
                + (6 if sent.get("energy/decision") else 0),
                # The vision node drops frames it has no time for undecoded (it keeps the latest of each
                # camera): of a flood of bad frames amid the mock's 15 fps, at least one is looked at.
                "refused": min(1, sent.get("sensors/caml/compressed", 0))}

        def counters():
            t = self.probe.topics()
            have = {"rejected_readings": t.get("energy/status", {}).get("rejected_readings", 0) - base["rejected_readings"],
                    "rejected_inputs": t.get("engagement/status", {}).get("rejected_inputs", 0) - base["rejected_inputs"],
                    "refused": t.get("vision/status", {}).get("refused", 0) - base["refused"]}
            return ["%s rose by %d, want %d" % (k, have[k], want[k]) for k in want if have[k] < want[k]]

        secs, problem = self.wait_recovered(t_end, "burst", same_pids=same, extra=counters)
        if unconnected and not problem:
            problem = "nothing subscribed to " + ", ".join(unconnected)
        return {"detail": ",".join(kinds), "seconds": secs, "problem": problem,
                "sent": sum(sent.values())}

    def idle(self, seconds):
        end = time.time() + seconds
        while time.time() < end:
            now = time.time()
            self.sample(now)
            self.remember_energy()
            time.sleep(min(0.25, max(0.0, end - now)))

    def remember_energy(self):
        e = self.probe.topics().get("energy/status") if self.probe else None
        if e and e["arrivals"]:
            c = e["episodes"]
            t = e["arrivals"][-1]
            if not self.energy_history or self.energy_history[-1] != (t, c):
                self.energy_history.append((t, c))
                self.energy_history = self.energy_history[-600:]

    # ---- the run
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
    def final_checks(self):
        now = time.time()
        final = inspect_tables(self.cli, self.data)
        for f, c in final.items():
            self.tables_seen.setdefault(f, []).append((now, c))
        for f, samples in sorted(self.tables_seen.items()):
            errs = [c["error"] for _, c in samples if "error" in c]
            if errs:
                self.failures.append("table %s did not load: %s" % (f, errs[0]))
            if f not in final:
                self.failures.append("table %s is gone at the end" % f)
            prev = None
            for t, c in samples:
                if "error" in c:
                    continue
                cur = (c["episodes"], c["steps"])
                if prev and (cur[0] < prev[0] or cur[0] + cur[1] < prev[0] + prev[1]):
                    self.failures.append("table %s went backwards at %.0f s: episodes, steps %s -> %s"
                                         % (f, t - (self.t_start or t), prev, cur))
                prev = cur
        # Learning went on to the end: the engagement tables' steps rose over the second half of the run.
        if self.t_start and not getattr(self, "interrupted", None):
            mid = self.t_start + (self.t_end - self.t_start) / 2

            def steps_at(t):
                total = 0
                for f, samples in self.tables_seen.items():
                    if f.startswith("engagement_"):
                        ok = [c for ts, c in samples if ts <= t and "error" not in c]
                        total += ok[-1]["steps"] if ok else 0
                return total
            self.steps_half = (steps_at(mid), steps_at(now))
            if self.steps_half[1] <= self.steps_half[0]:
                self.failures.append("the engagement tables learned nothing in the second half of the run (steps %d -> %d)"
                                     % self.steps_half)
        for need in ["energy.yaml", "engagement_alice.yaml", "engagement_bob.yaml"]:
            if need not in final:
                self.failures.append("no table %s at the end" % need)
        if self.a.vision:
            try:
                with open(os.path.join(self.data, "gallery.yaml"), "rb") as f:
                    if f.read() != self.gallery:
                        self.failures.append("the gallery changed during the soak (nobody enrolled)")
            except OSError as e:
                self.failures.append("the gallery is gone: %s" % e)
        leftovers = [f for f in os.listdir(self.data) if not f.endswith(".yaml")]
        if leftovers:
            self.failures.append("files other than tables in the data folder (temp files of a save?): %s" % leftovers)
        self.final_tables = final

    def rss_verdict(self):
        """Per node: worker and supervisor RSS at the start and the end, and whether it is flat.
        Workers restart with every master restart and kill, so the worker's end (median of the
        last 3 samples of the last instance that lived past --rss-warmup) is compared with the
        start (median of the first 6 samples past warm-up of the first instance that lived that
        long); supervisors mostly live through the whole run. Growth within the longest-lived
        instance is the least-squares slope over its second half, times that half's length.
        Tolerance: max(--rss-tol-mb MB, --rss-tol-pct %) for both."""
        rows = []
        for n in self.nodes:
            s = [x for x in self.rss[n] if x[2]]
            row = {"node": n, "ok": True, "why": []}
            inst = {}
            first_seen = {}
            for t, pid, kb, sup, skb in s:
                first_seen.setdefault(pid, t)
                inst.setdefault(pid, []).append((t - first_seen[pid], kb, t))
            warm = [(pid, [x for x in v if x[0] >= self.a.rss_warmup]) for pid, v in inst.items()]
            warm = [(pid, v) for pid, v in warm if v]
            row["instances"] = len(inst)
            tol = lambda ref: max(self.a.rss_tol_mb, ref * self.a.rss_tol_pct / 100)
            if not warm:  # a short run with many faults: no worker verdict (the supervisors still get one)
                row.update(start=None, end=None)
                row["note"] = "no worker lived %.0f s" % self.a.rss_warmup
                longest, start = [], 0.0
            else:
                first, last = warm[0][1], warm[-1][1]
                start = statistics.median(x[1] for x in first[:6]) / 1024
                end = statistics.median(x[1] for x in last[-3:]) / 1024
                row.update(start=start, end=end)
                if end - start > tol(start):
                    row["ok"] = False
                    row["why"].append("worker %.1f -> %.1f MB" % (start, end))
                longest = max(warm, key=lambda w: w[1][-1][0] - w[1][0][0])[1]
            half = longest[len(longest) // 2:]
            if len(half) >= 4:
                span = half[-1][0] - half[0][0]
                growth = linear_slope([(x[0], x[1] / 1024) for x in half]) * span
                row["growth"] = growth
                row["span"] = span
                if growth > tol(start):
                    row["ok"] = False
                    row["why"].append("worker grew %.1f MB over %.0f s" % (growth, span))
            sups = {}
            for t, pid, kb, sup, skb in s:
                if sup and skb:
                    sups.setdefault(sup, []).append((t, skb / 1024))
            if sups:
                lsup = max(sups.values(), key=len)
                row["sup_start"], row["sup_end"] = lsup[0][1], lsup[-1][1]
                sref = statistics.median(x[1] for x in lsup[:6])
                send = statistics.median(x[1] for x in lsup[-3:])
                if send - sref > tol(sref):
                    row["ok"] = False
                    row["why"].append("supervisor %.1f -> %.1f MB" % (sref, send))
            rows.append(row)
        return rows

    def report(self, interrupted):
        a = self.a
        dur = ((getattr(self, "t_end", None) or time.time()) - self.t_start) if self.t_start else 0.0
        hours = self.hours_done + self.hours_last
        print()
        print("soak: %.1f min (faults for %g min, then %g s without; seed %d, battery x%g, vision %s, save_period %g s),"
              " %.1f simulated battery hours (summed over the mock's instances: its battery starts full again with"
              " every restart of its worker)"
              % (dur / 60, a.minutes, a.save_period + 3, a.seed, a.time_scale, "on" if a.vision else "off",
                 a.save_period, hours))
        if getattr(self, "vision_last", None):
            f, pr = self.vision_last
            print("  vision (its last instance): %d frames received, %d processed (%.0f %%; the rest dropped to keep up)"
                  % (f, pr, 100.0 * pr / f if f else 0))
        if getattr(self, "steps_half", None):
            print("  engagement steps learned (all tables): %d at half time, %d at the end" % self.steps_half)
        if self.flat > 0:
            print("  (the mock's battery ran flat for %.0f s in one instance)" % self.flat)
        print()
        print("%-8s %8s %9s %11s %11s  %s" % ("fault", "injected", "recovered", "median (s)", "worst (s)", "details"))
        for kind in ["master", "kill", "burst"]:
            fs = [f for f in self.faults if f["kind"] == kind]
            ok = [f["seconds"] for f in fs if f["seconds"] is not None and not f["problem"]]
            detail = ""
            if kind == "master":
                fk = [f["from_kill"] for f in fs if f.get("from_kill") is not None]
                detail = "from the new master; from the kill: worst %.2f s" % max(fk) if fk else ""
            elif kind == "kill":
                by = {}
                for f in fs:
                    by.setdefault(f["detail"], []).append(f["seconds"])
                detail = ", ".join("%s %s" % (k, "/".join("%.1f" % x if x is not None else "X" for x in v))
                                   for k, v in sorted(by.items()))
            elif kind == "burst":
                detail = "%d bad messages" % sum(f.get("sent", 0) for f in fs)
            print("%-8s %8d %9d %11s %11s  %s" % (kind, len(fs), len(ok),
                                                 "%.2f" % statistics.median(ok) if ok else "-",
                                                 "%.2f" % max(ok) if ok else "-", detail))
        print()
        print("%-20s %5s %9s %9s %9s %9s %9s  %s" % ("node RSS (MB)", "inst", "start", "end", "growth", "sup start",
                                                    "sup end", "verdict"))
        self.rss_rows = self.rss_verdict()
        for r in self.rss_rows:
            f = lambda v: "%.1f" % v if v is not None else "-"
            print("%-20s %5d %9s %9s %9s %9s %9s  %s" % (
                r["node"], r.get("instances", 0), f(r.get("start")), f(r.get("end")),
                f(r.get("growth")) + ("/%.0fs" % r["span"] if r.get("span") else ""),
                f(r.get("sup_start")), f(r.get("sup_end")),
                ("flat" + (" (%s)" % r["note"] if r.get("note") else "")) if r["ok"]
                else "NOT FLAT: " + "; ".join(r["why"])))
            if not r["ok"] and not interrupted:
                self.failures.append("RSS of %s: %s" % (r["node"], "; ".join(r["why"])))
        print()
        for f, c in sorted(getattr(self, "final_tables", {}).items()):
            first = next((x for _, x in self.tables_seen.get(f, []) if "error" not in x), None)
            print("table %-26s %s" % (f, c.get("error") or "loads: episodes %d -> %d, steps %d -> %d" % (
                first["episodes"] if first else 0, c["episodes"], first["steps"] if first else 0, c["steps"])))
        if self.energy_checks:
            print("battery learner after a kill -9 or master restart: came back with its saved episodes %d of %d times"
                  % (sum(self.energy_checks), len(self.energy_checks)))
        print()
        if interrupted:
            print("soak: interrupted (%s)" % interrupted)
        for f in self.failures:
            print("FAILED: " + f)
        print("soak: %s (run folder %s)" % ("FAILED" if self.failures else ("interrupted" if interrupted else "passed"),
                                            self.dir))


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
