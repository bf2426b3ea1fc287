#!/usr/bin/env python3
"""Kills the coordinator (SIGKILL) at a random moment of a job, restarts it at once on its
journal (as `mapalign launch` does, without launch's backoff), and checks the job's result.

    python3 bench/coordinator_kill_bench.py --bin build/bin [--runs 20] [--src A --dst B]
        [--delay-ms MS] [--domain N]

Prints the undisturbed time of `submit` (median of 3), then per run the moment of the kill,
the job's time and whether its JSON (without times_ms) is identical to `mapalign align`'s, and
a summary: correct runs, and the largest extra time over the undisturbed one (target: 20/20,
each within 3 s). Not a ctest test.
"""
import argparse
import json
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def without_times(text):
    return re.sub(r'"times_ms":\{[^}]*\}', "", text.strip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--src", default=os.path.join(ROOT, "samples", "office_scan.png"))
    ap.add_argument("--dst", default=os.path.join(ROOT, "samples", "office_layout.png"))
    ap.add_argument("--delay-ms", type=int, default=50,
                    help="scorers' pause before each batch: makes the job long enough to be "
                         "killed in any of its rounds")
    ap.add_argument("--domain", type=int, default=79)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    random.seed(a.seed)
    domain = a.domain + int(os.environ.get("MAPALIGN_TEST_DOMAIN_OFFSET", "0") or 0)
    env = dict(os.environ)
    env["CYCLONEDDS_URI"] = "file://" + os.path.join(ROOT, "configs", "cyclonedds",
                                                     "loopback.xml")
    work = tempfile.mkdtemp(prefix="mapalign_kill_bench_")
    journal = os.path.join(work, "journal.sqlite")
    procs = []

    def start(exe, *args, log):
        f = open(os.path.join(work, log + ".log"), "ab")
        p = subprocess.Popen([os.path.join(a.bin, exe), "--domain", str(domain), *args],
                             stdout=subprocess.DEVNULL, stderr=f, env=env)
        procs.append(p)
        return p

    def submit():
        t0 = time.monotonic()
        p = subprocess.Popen([os.path.join(a.bin, "mapalign"), "submit", a.src, a.dst,
                              "--domain", str(domain), "--timeout", "30"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        return p, t0

    want = subprocess.run([os.path.join(a.bin, "mapalign"), "align", a.src, a.dst],
                          capture_output=True, text=True, env=env)
    expected = without_times(want.stdout)
    try:
        coordinator = start("mapalign-coordinator", "--journal", journal, log="coordinator")
        start("mapalign-interpreter", log="interpreter")
        start("mapalign-hypothesizer", log="hypothesizer")
        for k in range(2):
            start("mapalign-scorer", "--delay-ms", str(a.delay_ms), log="scorer%d" % k)
        times = []
        for i in range(4):  # the first warms the caches (maps interpreted)
            p, t0 = submit()
            out, err = p.communicate(timeout=60)
            if p.returncode != 0 or without_times(out.decode()) != expected:
                print("undisturbed run failed:", err.decode(), file=sys.stderr)
                return 1
            if i > 0:
                times.append(time.monotonic() - t0)
        base = statistics.median(times)
        print("undisturbed submit: %.3f s (median of 3; runs %s)" %
              (base, ", ".join("%.3f" % t for t in times)))
        correct, extra = 0, []
        for run in range(a.runs):
            p, t0 = submit()
            moment = random.uniform(0, base)
            time.sleep(moment)
            coordinator.send_signal(signal.SIGKILL)
            coordinator.wait()
            procs.remove(coordinator)
            coordinator = start("mapalign-coordinator", "--journal", journal, log="coordinator")
            out, err = p.communicate(timeout=60)
            took = time.monotonic() - t0
            ok = p.returncode == 0 and without_times(out.decode()) == expected
            correct += ok
            extra.append(took - base)
            print("run %2d: killed at %.3f s, job %.3f s (+%.3f s), %s" %
                  (run + 1, moment, took, took - base,
                   "identical to align" if ok else "WRONG: exit %d %s" %
                   (p.returncode, err.decode().strip()[:200])))
        print("summary: %d/%d correct; extra time over undisturbed: median %.3f s, max %.3f s"
              % (correct, a.runs, statistics.median(extra), max(extra)))
        return 0 if correct == a.runs else 1
    finally:
        for p in procs:
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
        print("logs in", work)


if __name__ == "__main__":
    sys.exit(main())
