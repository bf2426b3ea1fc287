#!/usr/bin/python3
"""Fleet benchmark: robots streaming growing maps to `mapalign launch --reference`.

Runs the pipeline and the fleet on one machine (loopback), `mapalign replay` as the robots
(the F5 sensor maps of ../shared/halmstad, each revealed in --steps growing versions) and
`mapalign results --follow` as the observer, then prints:
  - latency, keyed by publication (replay loops, so a version is published again and again):
    from each publication to the first placement answering that version after it (median,
    p95, max, and how many publications got one), and to the first placement answering that
    version or a later publication of the robot (what a robot waits under overload, where most
    versions are superseded before their turn);
  - how often each robot was placed (the longest gap between two placements of one robot) and
    aligned (the longest wait between two jobs of one robot), jobs timed out or presumed lost;
  - resident memory of every process at minute 1 and at the end;
  - placements (status ok: at or above the confidence threshold, what the merged map uses) that
    are wrong by the strict criterion of evaluate.py, or of another robot's map, with their
    confidence; answers below the threshold are counted apart (never placed, not judged);
  - loopback bytes per re-alignment over the run (all DDS traffic, discovery included).

    bench/fleet_bench.py --bin build/bin --robots 16 --period 2 --duration 300
    bench/fleet_bench.py --bin build/bin --robots 64 --period 1 --duration 300   # overload
    bench/fleet_bench.py --bin build/bin --bytes     # one robot re-aligned, reference cached
"""
import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

from proc_stats import children_of, cpu_seconds, rss_mb


def lo_bytes():
    with open("/proc/net/dev") as f:
        for line in f:
            if line.strip().startswith("lo:"):
                return int(line.split(":")[1].split()[0])
    return 0


def percentile(values, p):
    if not values:
        return float("nan")
    values = sorted(values)
    k = min(len(values) - 1, max(0, int(math.ceil(p / 100.0 * len(values))) - 1))
    return values[k]


def success(gt_pair, matrix):
    """evaluate.py's criterion: e^2 <= 2 e_gt^2 + (0.06 r_d)^2."""
    src, dst = gt_pair["src_keypoints"], gt_pair["dst_keypoints"]
    n = len(src)
    cx = sum(p[0] for p in dst) / n
    cy = sum(p[1] for p in dst) / n
    r_d = math.sqrt(sum((p[0] - cx) ** 2 + (p[1] - cy) ** 2 for p in dst) / n)
    e2 = 0.0
    for (xs, ys), (xd, yd) in zip(src, dst):
        x = matrix[0][0] * xs + matrix[0][1] * ys + matrix[0][2]
        y = matrix[1][0] * xs + matrix[1][1] * ys + matrix[1][2]
        e2 += (x - xd) ** 2 + (y - yd) ** 2
    e2 /= n
    return e2 <= 2 * gt_pair["rms_residual"] ** 2 + (0.06 * r_d) ** 2


class Lines(threading.Thread):
    """Reads a process's stdout JSON lines, stamping each with CLOCK_MONOTONIC (ms)."""

    def __init__(self, proc):
        super().__init__(daemon=True)
        self.proc, self.lines = proc, []

    def run(self):
        for raw in self.proc.stdout:
            try:
                self.lines.append((time.monotonic() * 1000, json.loads(raw)))
            except ValueError:
                pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "../../shared/halmstad"))
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--period", type=float, default=2.0)
    ap.add_argument("--duration", type=float, default=300)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--scorers", type=int, default=2)
    ap.add_argument("--domain", type=int, default=61)
    ap.add_argument("--fleet-arg", action="append", default=[])
    ap.add_argument("--journal", default=None,
                    help="the coordinator's journal (default: a new one in the work dir, so an "
                         "earlier run on the same domain is not recovered)")
    ap.add_argument("--bytes", action="store_true", help="measure one re-alignment's bytes")
    a = ap.parse_args()
    mapalign = os.path.join(a.bin, "mapalign")
    env = dict(os.environ)
    src_dir = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["CYCLONEDDS_URI"] = "file://" + os.path.join(src_dir, "configs/cyclonedds/loopback.xml")
    with open(os.path.join(a.data, "gt.json")) as f:
        gt = json.load(f)
    maps_dir = os.path.join(a.data, "maps/F5")
    reference = os.path.join(maps_dir, "F5_layout.png")
    work = tempfile.mkdtemp(prefix="fleet_bench_")
    log = open(os.path.join(work, "launch.log"), "w")
    launch_args = [mapalign, "launch", "--domain", str(a.domain), "--scorers", str(a.scorers),
                   "--reference", reference, "--journal",
                   a.journal or os.path.join(work, "journal.sqlite")]
    for kv in a.fleet_arg:
        launch_args += ["--fleet-arg", kv]
    if a.bytes:
        # The merged map (a few MB every merge period) is not re-alignment traffic; nor is what
        # the machine's loopback carries while the fleet holds an answer below confirm-below
        # for a later version to agree (15 s here, with the pipeline's topics silent but for
        # status: `mapalign topics`): every answer is published at once.
        launch_args += ["--fleet-arg", "merge-period=100000", "--fleet-arg", "confirm-below=0"]
    launch = subprocess.Popen(launch_args, env=env, stderr=log, stdout=log)
    time.sleep(2)
    results = subprocess.Popen([mapalign, "results", "--follow", "--domain", str(a.domain)],
                               env=env, stdout=subprocess.PIPE, text=True)
    observer = Lines(results)
    observer.start()
    try:
        if a.bytes:
            return measure_bytes(a, mapalign, env, maps_dir, observer)
        result = run_load(a, mapalign, env, maps_dir, gt, launch, observer, work)
        return result
    finally:
        results.send_signal(signal.SIGINT)
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=20)
        log.close()


def wait_for_version(observer, robot, version, timeout_s, placed=True):
    """Until the robot's version is placed (status ok), or with placed=False answered at all
    (also no_alignment: aligned, just not confidently)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for _, p in observer.lines:
            if p.get("robot") != robot or p.get("version") != version:
                continue
            if p.get("status") == "ok" or (not placed and p.get("status") != "pending"):
                return True
        time.sleep(0.05)
    return False


def measure_bytes(a, mapalign, env, maps_dir, observer):
    """One robot: its first version answered (the reference interpreted and cached), then the
    loopback bytes while its second version is published, aligned and placed."""
    full = os.path.join(maps_dir, "F5_03.png")
    half_dir = tempfile.mkdtemp(prefix="fleet_bytes_")
    os.symlink(full, os.path.join(half_dir, "F5_03.png"))
    replay = [mapalign, "replay", half_dir, "--robots", "1", "--grow", "--steps", "2",
              "--period", "15", "--domain", str(a.domain), "--hold", "5"]
    proc = subprocess.Popen(replay, env=env, stdout=subprocess.PIPE, text=True)
    publisher = Lines(proc)
    publisher.start()
    while len(publisher.lines) < 1:
        time.sleep(0.05)
    first = publisher.lines[0][1]
    # Answered is enough: the reference is interpreted and cached (half a map is often not
    # placed: below the confidence threshold).
    if not wait_for_version(observer, first["robot"], first["version"], 60, placed=False):
        sys.exit("first version never answered")
    time.sleep(2)  # quiet again
    # What the idle processes send anyway (discovery, heartbeats), to tell apart.
    idle_start, t0 = lo_bytes(), time.monotonic()
    time.sleep(3)
    idle_rate = (lo_bytes() - idle_start) / (time.monotonic() - t0)
    while len(publisher.lines) < 2:
        time.sleep(0.01)
    before, t1 = lo_bytes(), time.monotonic()
    second = publisher.lines[1][1]
    if not wait_for_version(observer, second["robot"], second["version"], 60):
        sys.exit("second version never placed")
    after, t2 = lo_bytes(), time.monotonic()
    proc.wait()
    raw = after - before
    print("bytes on loopback for one re-alignment (reference cached): %.0f KB in %.2f s, of which "
          "%.0f KB idle traffic (%.1f KB/s) -> %.0f KB for the re-alignment; the robot's map "
          "itself: %.0f KB deflated; target <= 300 KB"
          % (raw / 1024.0, t2 - t1, idle_rate * (t2 - t1) / 1024.0, idle_rate / 1024.0,
             (raw - idle_rate * (t2 - t1)) / 1024.0, second["bytes"] / 1024.0))
    return 0


def log_seconds(line):
    hms = line.split()[0].split(":")
    return int(hms[0]) * 3600 + int(hms[1]) * 60 + float(hms[2])


def latencies_by_publication(publications, placements):
    """publications: (t_ms, robot, version) in time order; placements: (t_ms, placement) of
    status ok answering a version anew (not a kept placement republished). Returns, per
    publication, the latency (ms) to the first placement answering its version after it, and
    the latency to the first placement answering its version or a later publication of its
    robot (None: none by the end)."""
    exact, fresh = [None] * len(publications), [None] * len(publications)
    events = sorted([(t, 0, i) for i, (t, _, _) in enumerate(publications)] +
                    [(t, 1, i) for i, (t, _) in enumerate(placements)])
    waiting_exact, waiting_fresh = {}, {}  # robot -> {version: [pub]}, robot -> [pub]
    last_published = {}  # (robot, version) -> its latest publication index so far
    for t, kind, i in events:
        if kind == 0:
            _, robot, version = publications[i]
            waiting_exact.setdefault(robot, {}).setdefault(version, []).append(i)
            waiting_fresh.setdefault(robot, []).append(i)
            last_published[(robot, version)] = i
            continue
        p = placements[i][1]
        robot, version = p["robot"], p["version"]
        for k in waiting_exact.get(robot, {}).pop(version, []):
            exact[k] = t - publications[k][0]
        # The placement is as new as the latest publication of its version before it.
        newest = last_published.get((robot, version))
        if newest is None:
            continue
        still = []
        for k in waiting_fresh.get(robot, []):
            if k <= newest:
                fresh[k] = t - publications[k][0]
            else:
                still.append(k)
        waiting_fresh[robot] = still
    return exact, fresh


def summary(values_ms):
    values = [v for v in values_ms if v is not None]
    if not values:
        return "none"
    return "median %.2f s, p95 %.2f s, max %.2f s" % (
        percentile(values, 50) / 1000, percentile(values, 95) / 1000,
        percentile(values, 100) / 1000)


def run_load(a, mapalign, env, maps_dir, gt, launch, observer, work):
    load_start = os.getloadavg()
    replay = subprocess.Popen(
        [mapalign, "replay", maps_dir, "--robots", str(a.robots), "--period", str(a.period),
         "--grow", "--steps", str(a.steps), "--rounds", "0", "--domain", str(a.domain)],
        env=env, stdout=subprocess.PIPE, text=True)
    publisher = Lines(replay)
    publisher.start()
    start = time.monotonic()
    bytes_start = lo_bytes()
    memory, cpu = {}, {}  # minute -> {name: rss}; name -> CPU seconds at the last sample
    while time.monotonic() - start < a.duration:
        time.sleep(5)
        minute = int((time.monotonic() - start) // 60)
        procs = children_of(launch.pid) + [(replay.pid, "replay")]
        memory[minute] = {"%s[%d]" % (name, pid): rss_mb(pid) for pid, name in procs}
        cpu.update({"%s[%d]" % (name, pid): cpu_seconds(pid) for pid, name in procs})
    bytes_total = lo_bytes() - bytes_start
    load_end = os.getloadavg()
    end_ms = time.monotonic() * 1000
    replay.send_signal(signal.SIGINT)
    replay.wait(timeout=30)
    time.sleep(1)  # the placements of the last jobs

    # Every publication, in order (a looping replay publishes each version many times).
    publications, info = [], {}  # info: (robot, version) -> (file, step, steps)
    for _, line in publisher.lines:
        publications.append((line["t_ms"], line["robot"], line["version"]))
        info.setdefault((line["robot"], line["version"]),
                        (os.path.splitext(os.path.basename(line["map"]))[0], line["step"],
                         line["steps"]))
    # New answers only: a placement kept when a newer version failed is republished with the
    # failure as its reason, and one is republished when its robot goes stale.
    answers = [(t, p) for t, p in observer.lines
               if p.get("status") == "ok" and not p.get("reason") and not p.get("stale")
               and (p.get("robot"), p.get("version")) in info]
    exact, fresh = latencies_by_publication(publications, answers)
    # Publications in the last 10 s may not have had their turn yet.
    settled = [k for k, (t, _, _) in enumerate(publications) if t < end_ms - 10000]

    placements_by_robot, wrong, judged, seen, bands = {}, [], 0, set(), {}
    pairs = gt["pairs"]
    for t, p in answers:
        key = (p["robot"], p["version"])
        placements_by_robot.setdefault(p["robot"], []).append(t)
        if key in seen:
            continue  # the same version placed again (replayed): judged once
        seen.add(key)
        name, step, steps = info[key]
        # A growing map's first steps may show too little of the building to align: judged
        # from half revealed on.
        if 2 * step >= steps:
            judged += 1
            right = success(pairs[name + "->F5_layout"], p["matrix"])
            if not right:
                wrong.append((p["robot"], name, step, round(p.get("confidence", -1), 3)))
            band = min(4, int(5 * step / steps))  # 50-60 %, ..., 80-100 % revealed
            bands.setdefault(band, [0, 0])[0 if right else 1] += 1
    gaps = []  # (longest gap s, robot, from s, to s since the start)
    for robot, times in placements_by_robot.items():
        times = [start * 1000] + sorted(times) + [(start + a.duration) * 1000]
        gaps.append(max(((b - c) / 1000.0, robot, c / 1000.0 - start, b / 1000.0 - start)
                        for c, b in zip(times, times[1:])))
    files = {robot: name for (robot, _), (name, _, _) in info.items()}

    # From the pipeline's log: every job the coordinator received (robot in the job id), how
    # it ended, and what the fleet gave up on.
    starts, ended, lost, expired = {}, {}, 0, 0
    with open(os.path.join(work, "launch.log")) as f:
        for line in f:
            if "mapalign-fleet[" in line:
                lost += "presumed lost" in line
                expired += " timed out: " in line
                continue
            if "mapalign-coordinator[" not in line or ":fleet/" not in line:
                continue
            if "from mapalign-fleet" in line:
                robot = line.split(":fleet/")[1].split(":", 1)[1].split("@")[0]
                starts.setdefault(robot, []).append(log_seconds(line))
                continue
            for kind in ("ok", "no_alignment", "timeout", "error"):
                if "' %s: " % kind in line:
                    ended[kind] = ended.get(kind, 0) + 1
    waits = [max(b - c for c, b in zip(ts, ts[1:])) for ts in starts.values() if len(ts) > 1]

    print("robots %d publishing every %.1f s, %d growing versions per map, %.0f s, %d scorers; "
          "load average (1, 5, 15 min) at the start %.2f %.2f %.2f, at the end %.2f %.2f %.2f"
          % ((a.robots, a.period, a.steps, a.duration, a.scorers) + load_start + load_end))
    print("publications %d of %d distinct versions; new placements %d (robots placed: %d of %d)"
          % (len(publications), len(info), len(answers), len(placements_by_robot), a.robots))
    answered = [exact[k] for k in settled if exact[k] is not None]
    print("latency publication -> first placement answering that version after it: %s; "
          "%d of %d publications (before the last 10 s) got one, the others were superseded "
          "(a newer version aligned first), too small to align or below the confidence "
          "threshold" % (summary(answered), len(answered), len(settled)))
    caught = [fresh[k] for k in settled if fresh[k] is not None]
    print("latency publication -> first placement of that version or a later publication of "
          "the robot: %s; %d of %d publications" % (summary(caught), len(caught), len(settled)))
    worst = max(gaps) if gaps else (-1, "-", 0, 0)
    print("longest time a robot went without a new ok placement: %.1f s (%s, %s, from %.0f s to "
          "%.0f s of the run; a map too small to align, or aligned below the confidence "
          "threshold, is not placed)" % (worst[0], worst[1], files.get(worst[1], "-"), worst[2],
                                          worst[3]))
    print("alignments started: %d for %d robots; longest wait between two of one robot: %.1f s"
          % (sum(len(v) for v in starts.values()), len(starts), max(waits) if waits else -1))
    print("jobs ended: %s; the fleet presumed %d lost and timed out %d"
          % (", ".join("%s %d" % kv for kv in sorted(ended.items())) or "none", lost, expired))
    print("placements wrong by evaluate.py's criterion (status ok, maps at least half "
          "revealed, each robot version judged once): %d of %d %s"
          % (len(wrong), judged, wrong[:5]))
    print("  right/wrong by how much of the map was revealed: " + ", ".join(
        "%d-%d %%: %d/%d" % (max(50, 20 * b), 20 * b + 20, bands[b][0], bands[b][1])
        for b in sorted(bands)))
    print("  answers below the confidence threshold or without alignment (never placed, not in "
          "the merged map, not judged): %d" % ended.get("no_alignment", 0))
    print("loopback bytes per placement: %.0f KB (all traffic / placements)"
          % (bytes_total / 1024.0 / max(1, len(answers))))
    minutes = sorted(memory)
    print("CPU seconds over the run (of %.0f s wall, 2 cores): %s" % (a.duration, ", ".join(
        "%s %.0f" % (name, cpu[name] or 0) for name in sorted(cpu))))
    print("resident memory, MB, at the end of minutes %s:" % " ".join(str(m) for m in minutes))
    for name in sorted(memory.get(minutes[-1], {}) if minutes else {}):
        print("  %-28s %s" % (name, " ".join("%7.1f" % (memory[m].get(name) or float("nan"))
                                            for m in minutes)))
    print("work dir (launch log): %s" % work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
