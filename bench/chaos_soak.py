#!/usr/bin/env python3
"""Chaos soak: clients submit jobs continuously while a killer SIGKILLs a random pipeline
process every few seconds and `mapalign launch` restarts it.

    python3 bench/chaos_soak.py --bin build/bin [--duration 300] [--clients 4]
        [--kill-period 3] [--domain N]

Runs `mapalign launch --scorers 2` (coordinator on a journal), --clients threads each running
`mapalign submit` one job after another (the sample pair, alternately in both directions),
a killer picking a kind (coordinator, interpreter, hypothesizer, scorer; in shuffled rounds)
and killing its current process (pids from launch's log), and `mapalign echo mapalign/results` recording
every result sample. At the end it prints the jobs submitted, how many got a result
identical to `mapalign align`, the jobs with more than one distinct result (a result changed
after publication), the kills per kind and the job times. Issue 8's target: >= 1,000 jobs,
all correct, 0 changed, every kind killed at least 20 times (5 minutes, 4 clients, 3 s).
Not a ctest test.
"""
import argparse
import collections
import json
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KINDS = ["coordinator", "interpreter", "hypothesizer", "scorer"]


def without_times(text):
    return re.sub(r'"times_ms":\{[^}]*\}', "", text.strip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--duration", type=float, default=300)
    ap.add_argument("--clients", type=int, default=4)
    ap.add_argument("--kill-period", type=float, default=3)
    ap.add_argument("--timeout", type=float, default=60, help="each submit's --timeout")
    ap.add_argument("--domain", type=int, default=77)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    random.seed(a.seed)
    domain = a.domain + int(os.environ.get("MAPALIGN_TEST_DOMAIN_OFFSET", "0") or 0)
    env = dict(os.environ)
    env["CYCLONEDDS_URI"] = "file://" + os.path.join(ROOT, "configs", "cyclonedds",
                                                     "loopback.xml")
    work = tempfile.mkdtemp(prefix="mapalign_chaos_")
    exe = os.path.join(a.bin, "mapalign")
    scan = os.path.join(ROOT, "samples", "office_scan.png")
    layout = os.path.join(ROOT, "samples", "office_layout.png")
    pairs = [(scan, layout), (layout, scan)]
    expected = {}
    for p in pairs:
        r = subprocess.run([exe, "align", *p], capture_output=True, text=True, env=env)
        expected[p] = (r.returncode, without_times(r.stdout))

    launch_log = os.path.join(work, "launch.log")
    launch = subprocess.Popen([exe, "launch", "--domain", str(domain), "--scorers", "2",
                               "--journal", os.path.join(work, "journal.sqlite")],
                              stdout=subprocess.DEVNULL, stderr=open(launch_log, "wb"), env=env)
    echo = subprocess.Popen([exe, "echo", "mapalign/results", "--domain", str(domain), "--json"],
                            stdout=open(os.path.join(work, "results.jsonl"), "wb"),
                            stderr=subprocess.DEVNULL, env=env)
    time.sleep(2)
    stop = threading.Event()
    lock = threading.Lock()
    jobs = []  # (pair, exit code, output ok, seconds, stderr)

    def client(k):
        i = k
        while not stop.is_set():
            pair = pairs[i % 2]
            i += 1
            t0 = time.monotonic()
            r = subprocess.run([exe, "submit", *pair, "--domain", str(domain), "--timeout",
                                str(a.timeout)], capture_output=True, text=True, env=env)
            took = time.monotonic() - t0
            want_code, want_out = expected[pair]
            ok = r.returncode == want_code and without_times(r.stdout) == want_out
            with lock:
                jobs.append((pair, r.returncode, ok, took, r.stderr.strip()[-300:]))

    def current_pids():
        pids = {}
        with open(launch_log, errors="replace") as f:
            for line in f:
                m = re.search(r"(?:re)?started (\w+)(?: \d+)? \(pid (\d+)", line)
                if m:
                    name = line[line.index("started ") + 8:line.index(" (pid")]
                    pids[name] = int(m.group(2))
        return pids

    kills = collections.Counter()

    def killer():
        # Kinds in a shuffled round: random, and every kind killed as often as the others.
        cycle = []
        while not stop.wait(a.kill_period):
            if not cycle:
                cycle = random.sample(KINDS, len(KINDS))
            kind = cycle.pop()
            names = [n for n in current_pids() if n.split()[0] == kind]
            if not names:
                continue
            name = random.choice(names)
            try:
                os.kill(current_pids()[name], signal.SIGKILL)
                kills[kind] += 1
            except (ProcessLookupError, KeyError):
                pass

    threads = [threading.Thread(target=client, args=(k,)) for k in range(a.clients)]
    threads.append(threading.Thread(target=killer))
    t_start = time.monotonic()
    for t in threads:
        t.start()
    try:
        time.sleep(a.duration)
    finally:
        stop.set()
        for t in threads:
            t.join()
        time.sleep(2)
        echo.send_signal(signal.SIGINT)
        launch.send_signal(signal.SIGTERM)
        for p in (echo, launch):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
    elapsed = time.monotonic() - t_start

    # Every result sample seen: a job id with two different results was changed.
    by_job = collections.defaultdict(set)
    with open(os.path.join(work, "results.jsonl"), errors="replace") as f:
        for line in f:
            try:
                s = json.loads(line)
            except ValueError:
                continue
            sample = s.get("sample", s)
            job = sample.get("job_id")
            if job is None:
                continue
            sample.pop("times_ms", None)
            by_job[job].add(json.dumps(sample, sort_keys=True))
    changed = [j for j, v in by_job.items() if len(v) > 1]
    correct = sum(1 for j in jobs if j[2])
    times = [j[3] for j in jobs]
    print("%.0f s, %d clients, a kill every %.1f s" % (elapsed, a.clients, a.kill_period))
    print("jobs: %d submitted, %d identical to align, %d wrong or failed" %
          (len(jobs), correct, len(jobs) - correct))
    print("results seen on mapalign/results: %d jobs, %d with more than one distinct result" %
          (len(by_job), len(changed)))
    print("kills: " + ", ".join("%s %d" % (k, kills[k]) for k in KINDS))
    if times:
        times.sort()
        print("job time: median %.2f s, p95 %.2f s, max %.2f s" %
              (statistics.median(times), times[int(0.95 * (len(times) - 1))], times[-1]))
    for j in [j for j in jobs if not j[2]][:5]:
        print("  failed: exit %d: %s" % (j[1], j[4]))
    print("logs in", work)
    return 0 if correct == len(jobs) and not changed else 1


if __name__ == "__main__":
    sys.exit(main())
