#!/usr/bin/python3
"""Fleet benchmark: robots streaming growing maps to `mapalign launch --reference`.

Runs the pipeline and the fleet on one machine (loopback), `mapalign replay` as the robots
(the F5 sensor maps of ../shared/halmstad, each revealed in --steps growing versions) and
`mapalign results --follow` as the observer, then prints:
  - latency from a version's publication to its placement: median, p95, max;
  - how often each robot was placed (the longest gap between two placements of one robot);
  - resident memory of every process at minute 1 and at the end;
  - placements that are wrong by the strict criterion of evaluate.py, or of another robot's map;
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


def rss_mb(pid):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def children_of(pid):
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                with open("/proc/%s/comm" % entry) as f:
                    out.append((int(entry), f.read().strip()))
        except OSError:
            pass
    return out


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
                   "--reference", reference]
    for kv in a.fleet_arg:
        launch_args += ["--fleet-arg", kv]
    if a.bytes:  # the merged map (a few MB every merge period) is not re-alignment traffic
        launch_args += ["--fleet-arg", "merge-period=100000"]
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


def wait_for_version(observer, robot, version, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for _, p in observer.lines:
            if p.get("robot") == robot and p.get("version") == version and p.get("status") == "ok":
                return True
        time.sleep(0.05)
    return False


def measure_bytes(a, mapalign, env, maps_dir, observer):
    """One robot: its first version aligned (the reference interpreted and cached), then the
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
    if not wait_for_version(observer, first["robot"], first["version"], 60):
        sys.exit("first version never placed")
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


def run_load(a, mapalign, env, maps_dir, gt, launch, observer, work):
    replay = subprocess.Popen(
        [mapalign, "replay", maps_dir, "--robots", str(a.robots), "--period", str(a.period),
         "--grow", "--steps", str(a.steps), "--rounds", "0", "--domain", str(a.domain)],
        env=env, stdout=subprocess.PIPE, text=True)
    publisher = Lines(replay)
    publisher.start()
    start = time.monotonic()
    bytes_start = lo_bytes()
    memory = {}  # minute -> {name: rss}
    while time.monotonic() - start < a.duration:
        time.sleep(5)
        minute = int((time.monotonic() - start) // 60)
        procs = children_of(launch.pid) + [(replay.pid, "replay")]
        memory[minute] = {"%s[%d]" % (name, pid): rss_mb(pid) for pid, name in procs}
    bytes_total = lo_bytes() - bytes_start
    replay.send_signal(signal.SIGINT)
    replay.wait(timeout=30)

    published = {}  # (robot, version) -> (first publication time (ms), file, step, steps)
    for _, line in publisher.lines:
        published.setdefault((line["robot"], line["version"]),
                             (line["t_ms"], os.path.splitext(os.path.basename(line["map"]))[0],
                              line["step"], line["steps"]))
    latencies, placements_by_robot, wrong, judged, seen, bands = [], {}, [], 0, set(), {}
    pairs = gt["pairs"]
    for t, p in observer.lines:
        key = (p.get("robot"), p.get("version"))
        if p.get("status") != "ok" or key in seen or key not in published:
            continue  # a placement republished (stale flag, reason) is not a new one
        seen.add(key)
        t_pub, name, step, steps = published[key]
        latencies.append(t - t_pub)
        placements_by_robot.setdefault(p["robot"], []).append(t)
        # A growing map's first steps may show too little of the building to align: judged
        # from half revealed on.
        if 2 * step >= steps:
            judged += 1
            right = success(pairs[name + "->F5_layout"], p["matrix"])
            if not right:
                wrong.append((p["robot"], name, step))
            band = min(4, int(5 * step / steps))  # 50-60 %, ..., 80-100 % revealed
            bands.setdefault(band, [0, 0])[0 if right else 1] += 1
    gaps = []
    for robot, times in placements_by_robot.items():
        times = [start * 1000] + sorted(times) + [(start + a.duration) * 1000]
        gaps.append(max(b - c for c, b in zip(times, times[1:])) / 1000.0)
    print("robots %d publishing every %.1f s, %d growing versions per map, %.0f s, %d scorers; "
          "load average at the end %.2f" % (a.robots, a.period, a.steps, a.duration, a.scorers,
                                            os.getloadavg()[0]))
    print("versions published %d, placements %d (robots placed: %d of %d)"
          % (len(published), len(latencies), len(placements_by_robot), a.robots))
    print("latency publish -> placement: median %.2f s, p95 %.2f s, max %.2f s"
          % (percentile(latencies, 50) / 1000, percentile(latencies, 95) / 1000,
             percentile(latencies, 100) / 1000))
    print("longest time a robot went without a new ok placement: %.1f s (a map too small to "
          "align is not placed)" % (max(gaps) if gaps else -1))
    # Starvation: how long a robot waited between two alignments started for it (the
    # coordinator logs every job it receives, with the robot in the job id).
    starts = {}
    with open(os.path.join(work, "launch.log")) as f:
        for line in f:
            if "from mapalign-fleet" not in line:
                continue
            hms = line.split()[0].split(":")
            t = int(hms[0]) * 3600 + int(hms[1]) * 60 + float(hms[2])
            robot = line.split(":fleet/")[1].split(":", 1)[1].split("@")[0]
            starts.setdefault(robot, []).append(t)
    waits = [max(b - a for a, b in zip(ts, ts[1:])) for ts in starts.values() if len(ts) > 1]
    print("alignments started: %d for %d robots; longest wait between two of one robot: %.1f s"
          % (sum(len(v) for v in starts.values()), len(starts), max(waits) if waits else -1))
    print("placements wrong by evaluate.py's criterion (maps at least half revealed): %d of %d %s"
          % (len(wrong), judged, wrong[:5]))
    print("  right/wrong by how much of the map was revealed: " + ", ".join(
        "%d-%d %%: %d/%d" % (max(50, 20 * b), 20 * b + 20, bands[b][0], bands[b][1])
        for b in sorted(bands)))
    print("loopback bytes per placement: %.0f KB (all traffic / placements)"
          % (bytes_total / 1024.0 / max(1, len(latencies))))
    minutes = sorted(memory)
    print("resident memory, MB, at the end of minutes %s:" % " ".join(str(m) for m in minutes))
    for name in sorted(memory.get(minutes[-1], {}) if minutes else {}):
        print("  %-28s %s" % (name, " ".join("%7.1f" % (memory[m].get(name) or float("nan"))
                                            for m in minutes)))
    print("work dir (launch log): %s" % work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
