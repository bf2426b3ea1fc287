#!/usr/bin/env python3
"""Resident memory of every pipeline process under constant load, on loopback.

    python3 bench/memory_bench.py --bin build/bin [--jobs 10000] [--batch 500]
        [--marks 2000,10000] [--src A --dst B] [--domain N]

Starts the pipeline (coordinator with a journal, interpreter, hypothesizer, 2 scorers) and
one `submit --pairs` client after another, each with --batch jobs of the same pair (the
arrangements are cached after the first: the load is the per-job traffic and bookkeeping).
Prints every process's RSS (MB, VmRSS) at each mark and the ratio of the last mark to the
first (issue 8's target: at most 1.10 for every process), then the RSS after 10 s idle.
Not a ctest test.
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

from proc_stats import rss_mb

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rss_or_nan(pid):
    value = rss_mb(pid)
    return float("nan") if value is None else value


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--jobs", type=int, default=10000)
    ap.add_argument("--batch", type=int, default=500)
    ap.add_argument("--marks", default="2000,4000,6000,8000,10000")
    ap.add_argument("--src", default=os.path.join(ROOT, "samples", "office_scan.png"))
    ap.add_argument("--dst", default=os.path.join(ROOT, "samples", "office_layout.png"))
    ap.add_argument("--domain", type=int, default=78)
    ap.add_argument("--wrap-coordinator", default="",
                    help="a command to run the coordinator under, e.g. 'heaptrack -o FILE'")
    ap.add_argument("--journal", default="",
                    help="the coordinator's journal (default: a file in the run's directory; "
                         "'none': in memory)")
    a = ap.parse_args()
    marks = [int(m) for m in a.marks.split(",")]
    domain = a.domain + int(os.environ.get("MAPALIGN_TEST_DOMAIN_OFFSET", "0") or 0)
    env = dict(os.environ)
    env["CYCLONEDDS_URI"] = "file://" + os.path.join(ROOT, "configs", "cyclonedds",
                                                     "loopback.xml")
    work = tempfile.mkdtemp(prefix="mapalign_memory_bench_")
    pairs = os.path.join(work, "pairs.txt")
    with open(pairs, "w") as f:
        for _ in range(a.batch):
            f.write("%s %s\n" % (a.src, a.dst))
    procs = {}

    def start(name, exe, *args):
        log = open(os.path.join(work, name + ".log"), "ab")
        wrap = a.wrap_coordinator.split() if name == "coordinator" else []
        procs[name] = subprocess.Popen(
            wrap + [os.path.join(a.bin, exe), "--domain", str(domain), *args],
            stdout=subprocess.DEVNULL, stderr=log, env=env, start_new_session=True)

    try:
        start("coordinator", "mapalign-coordinator", "--journal",
              a.journal or os.path.join(work, "journal.sqlite"))
        start("interpreter", "mapalign-interpreter")
        start("hypothesizer", "mapalign-hypothesizer")
        start("scorer1", "mapalign-scorer")
        start("scorer2", "mapalign-scorer")
        names = list(procs)
        done, rows, t0 = 0, [], time.monotonic()
        print("jobs   " + " ".join("%12s" % n for n in names) + "   jobs/s")
        while done < a.jobs:
            r = subprocess.run([os.path.join(a.bin, "mapalign"), "submit", "--pairs", pairs,
                                "--domain", str(domain), "--timeout", "300"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
            if r.returncode != 0:
                print("submit failed:", r.stderr.decode()[-500:], file=sys.stderr)
                return 1
            done += a.batch
            if done in marks:
                row = [rss_or_nan(procs[n].pid) for n in names]
                rows.append((done, row))
                print("%-6d " % done + " ".join("%12.1f" % v for v in row) +
                      "   %.1f" % (done / (time.monotonic() - t0)), flush=True)
        time.sleep(10)
        idle = [rss_or_nan(procs[n].pid) for n in names]
        print("idle   " + " ".join("%12.1f" % v for v in idle))
        if len(rows) >= 2:
            first, last = rows[0], rows[-1]
            print("ratio %d/%d " % (last[0], first[0]) +
                  " ".join("%12.3f" % (l / f) for l, f in zip(last[1], first[1])))
        return 0
    finally:
        for p in procs.values():  # the whole group: a --wrap-coordinator's child too
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        print("logs in", work)


if __name__ == "__main__":
    sys.exit(main())
