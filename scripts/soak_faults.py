"""The soak's faults (scripts/soak.py): a master restart, a kill -9 of a node, a burst of bad input,
each followed by the check that the suite recovered."""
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

from soak_util import *  # noqa: F401,F403


class SoakFaults:
    """The faults; mixed into `soak.Soak`, whose state they use."""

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
