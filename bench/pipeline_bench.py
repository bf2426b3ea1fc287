#!/usr/bin/env python3
"""Figures of the distributed pipeline (issue 3), printed one per line.

  bench/pipeline_bench.py [--bin build/bin] [--halmstad ../shared/halmstad] [--domain 90]

1. submit vs align on an F5 pair, processes warm (started, and warmed on another pair; the
   pair measured is new to them, so nothing is served from a cache), then the same submit
   again (arrangements cached by the interpreter).
2. throughput over a batch of F5 sensor->sensor pairs whose maps repeat (every pair of the
   first --maps sensor maps, at most --pairs), submitted together, 1 scorer vs 2 scorers, each
   scorer single-threaded (--threads 1), a fresh pipeline for each whose interpreter has
   already interpreted the maps (a warm-up job per map), so that the batch measures what
   scorers do: scoring and refinement. Alternated --repeats times (1, 2, 1, 2, ...) because the
   machine's load varies; medians.
3. kill -9 of a scorer holding a batch -> the coordinator reassigns it: time from the kill to
   the "lost" and "reassigned" log lines.
Runs on loopback (configs/cyclonedds/loopback.xml); needs nothing but the built binaries.

--secure runs instead the cost of DDS Security (README "Security"): test credentials from
configs/secure/make-test-credentials.sh, then, alternated plain / secure --repeats times, a
fresh pipeline of 2 scorers (--threads 1) with the maps interpreted, the batch of section 2
(one `submit --pairs` client) and the warm submit latency of section 1 (new maps each time);
medians and the secure / plain ratios.
"""
import argparse
import datetime
import itertools
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from proc_stats import cpu_seconds

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Pipeline:
    def __init__(self, bindir, domain, workdir, config, scorers, scorer_args=(), secure=None):
        self.bindir, self.domain, self.workdir = bindir, domain, workdir
        self.procs = []
        self.logs = {}
        common = ["--domain", str(domain), "--config", config]
        if secure:
            common += ["--secure", secure]
        self.start("coordinator", ["mapalign-coordinator"] + common)
        self.start("interpreter", ["mapalign-interpreter"] + common)
        self.start("hypothesizer", ["mapalign-hypothesizer"] + common)
        self.scorers = [self.start("scorer%d" % (i + 1),
                                   ["mapalign-scorer"] + common + list(scorer_args))
                        for i in range(scorers)]
        self.wait_log("coordinator", "ready on domain", 1, 20)
        for i in range(scorers):
            self.wait_log("coordinator", "joined", i + 1, 20)

    def start(self, name, argv):
        path = os.path.join(self.workdir, "%s_%d.log" % (name, self.domain))
        f = open(path, "w")
        p = subprocess.Popen([os.path.join(self.bindir, argv[0])] + argv[1:],
                             stdout=subprocess.DEVNULL, stderr=f)
        self.procs.append(p)
        self.logs[name] = path
        return p

    def log(self, name):
        with open(self.logs[name]) as f:
            return f.read()

    def wait_log(self, name, text, count, timeout):
        end = time.time() + timeout
        while self.log(name).count(text) < count:
            if time.time() > end:
                raise RuntimeError("%s: no %r in time:\n%s" % (name, text, self.log(name)))
            time.sleep(0.01)

    def cpu_seconds(self):
        """User + system CPU seconds so far of each process, by name (where the time goes)."""
        out = {}
        for name, p in zip(self.logs, self.procs):
            seconds = cpu_seconds(p.pid)
            if seconds is not None:
                out[name] = seconds
        return out

    def stop(self):
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()


def run(argv, check=True):
    start = time.time()
    r = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    took = time.time() - start
    if check and r.returncode not in (0, 4):
        raise RuntimeError("%s: exit %d: %s" % (" ".join(argv), r.returncode, r.stderr))
    return took, r


def without_times(json_text):
    return re.sub(r'"times_ms":\{[^}]*\}', "", json_text)


def log_time(line):
    """Wall-clock seconds of a log line's HH:MM:SS.mmm stamp (today)."""
    hms = line.split(" ", 1)[0]
    t = datetime.datetime.strptime(hms, "%H:%M:%S.%f").time()
    return datetime.datetime.combine(datetime.date.today(), t).timestamp()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--halmstad", default=os.path.join(ROOT, "..", "shared", "halmstad"))
    ap.add_argument("--domain", type=int, default=90)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pairs", type=int, default=91, help="pairs in the throughput batch")
    ap.add_argument("--maps", type=int, default=14, help="sensor maps the batch's pairs use")
    ap.add_argument("--skip", default="", help="sections to skip, e.g. 1,3")
    ap.add_argument("--secure", action="store_true",
                    help="measure the cost of DDS Security instead (batch and submit latency)")
    args = ap.parse_args()
    os.environ["CYCLONEDDS_URI"] = "file://" + os.path.join(ROOT, "configs/cyclonedds/loopback.xml")
    maps = os.path.join(args.halmstad, "maps", "F5")
    if not os.path.exists(os.path.join(maps, "F5_layout.png")):
        print("skipped: no F5 maps under", maps)
        return 0
    mapalign = os.path.join(args.bin, "mapalign")
    work = tempfile.mkdtemp(prefix="mapalign_pipeline_bench_")
    default_cfg = os.path.join(ROOT, "configs", "default.textproto")
    domain = args.domain

    if args.secure:
        security_cost(args, maps, mapalign, work, default_cfg, domain)
        return 0
    skip = set(args.skip.split(","))
    if "1" not in skip:
        submit_vs_align(args, maps, mapalign, work, default_cfg, domain)
    # 2. throughput, 1 vs 2 single-threaded scorers, on pairs whose maps repeat.
    if "2" not in skip:
        throughput(args, maps, mapalign, work, default_cfg, domain + 10)
    # 3. kill -9 -> reassignment.
    if "3" not in skip:
        kill_reassign(args, maps, mapalign, work, default_cfg, domain + 30)
    return 0


def submit_vs_align(args, maps, mapalign, work, default_cfg, domain):
    # 1. submit vs align on one F5 pair.
    src, dst = os.path.join(maps, "F5_01.png"), os.path.join(maps, "F5_layout.png")
    align_times, align_out = [], None
    for _ in range(args.repeats):
        took, r = run([mapalign, "align", src, dst, "--config", default_cfg])
        align_times.append(took)
        align_out = r.stdout
    pipe = Pipeline(args.bin, domain, work, default_cfg, 1)
    try:
        run([mapalign, "submit", os.path.join(maps, "F5_02.png"), os.path.join(maps, "F5_03.png"),
             "--domain", str(domain), "--config", default_cfg])  # warm-up on another pair
        fresh, cached = [], []
        for i in range(args.repeats):
            # A fresh copy each time: same pixels under a new map id, so nothing is cached.
            copy = os.path.join(work, "F5_01_copy%d.png" % i)
            with open(src, "rb") as a, open(copy, "wb") as b:
                b.write(a.read())
            copy_dst = os.path.join(work, "F5_layout_copy%d.png" % i)
            with open(dst, "rb") as a, open(copy_dst, "wb") as b:
                b.write(a.read())
            took, r = run([mapalign, "submit", copy, copy_dst, "--domain", str(domain),
                           "--config", default_cfg])
            fresh.append(took)
            same = without_times(r.stdout).replace(copy, src).replace(copy_dst, dst) == \
                without_times(align_out)
            if not same:
                print("MISMATCH submit vs align:\n", r.stdout, "\n", align_out)
            took, r = run([mapalign, "submit", copy, copy_dst, "--domain", str(domain),
                           "--config", default_cfg])
            cached.append(took)
    finally:
        pipe.stop()
    a, s, c = statistics.median(align_times), statistics.median(fresh), statistics.median(cached)
    print("F5_01->F5_layout align wall: %.3f s (median of %d)" % (a, args.repeats))
    print("F5_01->F5_layout submit wall, warm processes, new maps: %.3f s = %.2fx align" % (s, s / a))
    print("F5_01->F5_layout submit wall, warm, arrangements cached: %.3f s = %.2fx align" % (c, c / a))
    print("submit result identical to align (except times_ms): %s" % ("yes" if same else "NO"))



def parallel_capacity():
    """How many CPU-bound processes of this session run at once right now: the wall of one
    busy loop over the wall of two in parallel, x2 (2.0 on an idle 2-core machine). Others'
    work lowers it: with autogroup scheduling every session gets an equal share."""
    n = 3000000
    start = time.time()
    subprocess.run([sys.executable, "-c", "x=0\nfor i in range(%d): x+=i*i" % n])
    one = time.time() - start
    start = time.time()
    procs = [subprocess.Popen([sys.executable, "-c", "x=0\nfor i in range(%d): x+=i*i" % n])
             for _ in range(2)]
    for p in procs:
        p.wait()
    two = time.time() - start
    return 2 * one / two


def throughput(args, maps, mapalign, work, cfg, domain):
    names = sorted(n for n in os.listdir(maps) if re.match(r"F5_\d+\.png$", n))[:args.maps]
    paths = [os.path.join(maps, n) for n in names]
    batch = list(itertools.combinations(paths, 2))[:args.pairs]
    pairs_file = os.path.join(work, "pairs.txt")
    with open(pairs_file, "w") as f:
        f.write("".join("%s %s\n" % p for p in batch))
    walls, spans = {1: [], 2: []}, {1: [], 2: []}
    for rep in range(args.repeats):
        for scorers in (1, 2):
            domain += 1
            capacity = parallel_capacity()
            pipe = Pipeline(args.bin, domain, work, cfg, scorers, ["--threads", "1"])
            try:
                for i in range(len(paths)):  # the interpreter caches every map's arrangement
                    run([mapalign, "submit", paths[i], paths[(i + 1) % len(paths)], "--domain",
                         str(domain), "--config", cfg, "--timeout", "120"])
                before = pipe.log("coordinator").count("' ok: score")
                cpu_before = pipe.cpu_seconds()
                # One client for the whole batch (`submit --pairs`): 20 client processes would
                # cost about as much CPU as the scorers' work.
                took, r = run([mapalign, "submit", "--pairs", pairs_file, "--domain", str(domain),
                               "--config", cfg, "--timeout", "600"], check=False)
                if r.returncode not in (0, 4) or r.stdout.count("\n") != len(batch):
                    print("submit --pairs with %d scorers: exit %d, %d results: %s"
                          % (scorers, r.returncode, r.stdout.count("\n"), r.stderr))
                walls[scorers].append(took)
                # The pipeline's own span: the coordinator's first request of the batch to its
                # last result (without the client's start and discovery).
                lines = [l for l in pipe.log("coordinator").splitlines() if "#" in l]
                first = next(log_time(l) for l in lines if "' from mapalign submit" in l)
                last = max(log_time(l) for l in lines if re.search(r"' (ok|no_alignment)", l))
                spans[scorers].append(last - first)
                line = "  run %d, %d scorer(s): %d pairs in %.2f s = %.2f pairs/s (pipeline span " \
                    "%.2f s)" % (rep + 1, scorers, len(batch), took, len(batch) / took, last - first)
                if scorers == 2:
                    shares = [pipe.log("scorer%d" % (k + 1)).count(" refined in ") for k in (0, 1)]
                    line += "; candidates refined per scorer: %s" % "/".join(map(str, shares))
                cpu = pipe.cpu_seconds()
                line += "; CPU s: " + ", ".join(
                    "%s %.2f" % (k, cpu[k] - cpu_before.get(k, 0)) for k in sorted(cpu))
                done = pipe.log("coordinator").count("' ok: score") - before
                print(line + "; results ok: %d of %d; parallel capacity before: %.2f"
                      % (done, len(batch), capacity), flush=True)
            finally:
                pipe.stop()
    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    print("throughput, %d F5 sensor pairs (%d maps, cached), 1 thread per scorer: "
          "1 scorer %.2f pairs/s, 2 scorers %.2f pairs/s (medians of %d)"
          % (len(batch), len(paths), len(batch) / w1, len(batch) / w2, args.repeats))
    print("throughput 2 scorers / 1 scorer: %.2fx (per run: %s)" % (
        w1 / w2, ", ".join("%.2fx" % (a / b) for a, b in zip(walls[1], walls[2]))))
    s1, s2 = statistics.median(spans[1]), statistics.median(spans[2])
    print("throughput 2 scorers / 1 scorer, pipeline span (coordinator log): %.2fx (per run: %s)"
          % (s1 / s2, ", ".join("%.2fx" % (a / b) for a, b in zip(spans[1], spans[2]))))


def security_cost(args, maps, mapalign, work, cfg, domain):
    keys = os.path.join(work, "keys")
    subprocess.run([os.path.join(ROOT, "configs", "secure", "make-test-credentials.sh"), keys],
                   check=True, stdout=subprocess.DEVNULL)
    names = sorted(n for n in os.listdir(maps) if re.match(r"F5_\d+\.png$", n))[:args.maps]
    paths = [os.path.join(maps, n) for n in names]
    batch = list(itertools.combinations(paths, 2))[:args.pairs]
    pairs_file = os.path.join(work, "pairs.txt")
    with open(pairs_file, "w") as f:
        f.write("".join("%s %s\n" % p for p in batch))
    src, dst = os.path.join(maps, "F5_01.png"), os.path.join(maps, "F5_layout.png")
    walls, latency = {False: [], True: []}, {False: [], True: []}
    for rep in range(args.repeats):
        for secure in (False, True):
            domain += 1
            sec = ["--secure", keys] if secure else []
            capacity = parallel_capacity()
            pipe = Pipeline(args.bin, domain, work, cfg, 2, ["--threads", "1"],
                            secure=keys if secure else None)
            try:
                for i in range(len(paths)):  # the interpreter caches every map's arrangement
                    run([mapalign, "submit", paths[i], paths[(i + 1) % len(paths)], "--domain",
                         str(domain), "--config", cfg, "--timeout", "120"] + sec)
                took, r = run([mapalign, "submit", "--pairs", pairs_file, "--domain", str(domain),
                               "--config", cfg, "--timeout", "600"] + sec, check=False)
                if r.returncode not in (0, 4) or r.stdout.count("\n") != len(batch):
                    print("submit --pairs (%s): exit %d, %d results: %s"
                          % ("secure" if secure else "plain", r.returncode,
                             r.stdout.count("\n"), r.stderr))
                walls[secure].append(took)
                # Submit latency, warm processes, maps new to them (fresh copies).
                lat = []
                for k in range(3):
                    copy = os.path.join(work, "sec%d_%d_%d.png" % (secure, rep, k))
                    copy_dst = os.path.join(work, "sec%d_%d_%d_layout.png" % (secure, rep, k))
                    for a, b in ((src, copy), (dst, copy_dst)):
                        with open(a, "rb") as fa, open(b, "wb") as fb:
                            fb.write(fa.read())
                    t, r2 = run([mapalign, "submit", copy, copy_dst, "--domain", str(domain),
                                 "--config", cfg] + sec)
                    lat.append(t)
                latency[secure].append(statistics.median(lat))
                print("  run %d, %s: %d pairs in %.2f s = %.2f pairs/s; submit F5_01->F5_layout "
                      "%.3f s (median of 3); parallel capacity before: %.2f"
                      % (rep + 1, "secure" if secure else "plain ", len(batch), took,
                         len(batch) / took, statistics.median(lat), capacity), flush=True)
            finally:
                pipe.stop()
    wp, ws = statistics.median(walls[False]), statistics.median(walls[True])
    lp, ls = statistics.median(latency[False]), statistics.median(latency[True])
    print("security cost, %d F5 sensor pairs, 2 scorers: plain %.2f pairs/s, secure %.2f pairs/s:"
          " %.2fx the time (per run: %s)" % (
              len(batch), len(batch) / wp, len(batch) / ws, ws / wp,
              ", ".join("%.2fx" % (b / a) for a, b in zip(walls[False], walls[True]))))
    print("security cost, submit F5_01->F5_layout (warm, new maps): plain %.3f s, secure %.3f s:"
          " %.2fx (per run: %s)" % (
              lp, ls, ls / lp,
              ", ".join("%.2fx" % (b / a) for a, b in zip(latency[False], latency[True]))))


def kill_reassign(args, maps, mapalign, work, default_cfg, domain):
    src, dst = os.path.join(maps, "F5_01.png"), os.path.join(maps, "F5_layout.png")
    lost, reassigned = [], []
    for rep in range(args.repeats):
        domain += 1
        pipe = Pipeline(args.bin, domain, work, default_cfg, 2,
                        ["--capacity", "1", "--delay-ms", "400"])
        try:
            copy = os.path.join(work, "kill_src%d.png" % rep)
            with open(src, "rb") as a, open(copy, "wb") as b:
                b.write(a.read())
            sub = subprocess.Popen([mapalign, "submit", copy, dst, "--domain", str(domain),
                                    "--config", default_cfg], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
            pipe.wait_log("scorer1", " scored in ", 1, 60)
            time.sleep(0.1)  # inside its next batch
            killed_at = time.time()
            pipe.scorers[0].send_signal(signal.SIGKILL)
            pipe.wait_log("coordinator", "reassigned to", 1, 30)
            log = pipe.log("coordinator").splitlines()
            t_lost = next(log_time(l) for l in log if " lost: reassigning" in l)
            t_re = next(log_time(l) for l in log if "reassigned to" in l)
            lost.append(t_lost - killed_at)
            reassigned.append(t_re - killed_at)
            sub.wait(120)
        finally:
            pipe.stop()
    print("kill -9 -> scorer noticed lost: %s s" % ", ".join("%.2f" % x for x in lost))
    print("kill -9 -> batch reassigned:    %s s (max %.2f)" %
          (", ".join("%.2f" % x for x in reassigned), max(reassigned)))


if __name__ == "__main__":
    sys.exit(main())
