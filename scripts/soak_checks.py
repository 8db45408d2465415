"""The soak's final checks and report (scripts/soak.py): tables, counters, RSS, the summary."""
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


class SoakChecks:
    """The checks at the end and the report; mixed into `soak.Soak`."""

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
