#!/usr/bin/env python3
"""Fits the confidence model (ConfidenceOptions.weights) on `mapalign eval --out` files.

usage: fit_confidence.py --fit A.jsonl [B.jsonl ...] [--check C.jsonl ...] [--l2 0.01]
                         [--threshold 0.5 | --precision 0.99 [--precision-on A.jsonl ...]]
       fit_confidence.py --verify CONFIG.textproto A.jsonl [B.jsonl ...]

Each line of an eval --out file carries the pair's ConfidenceFeatures ("features", core.h
order) and whether its estimate passed the strict criterion ("success"). A logistic
regression with a small L2 penalty (Newton's method; plain Python, no numpy on this machine)
is fitted on the --fit files; the AUC and what the threshold keeps are printed for the fitted
and for the --check files (pairs not used for fitting), then the weights and the calibration
curve (isotonic regression of success on the model's output over the fitted pairs) as a
config block.
Pairs without an estimate (all-zero features) cannot be ok and are left out of the fit, and so
are ties (a rival as good as the winner, not ruled out by its open space): Confidence() caps
them at 0.5 whatever the model says, so they are scored here as at most 0.5.

The model is written twice, in Confidence() (coordinator.cpp) and here. --verify recomputes every
pair's confidence from its features with the weights and calibration of a config's confidence
block and compares it with the confidence mapalign printed: it fails (exit 1) on any difference,
so that a fit here never describes a model the binary does not compute.
"""
import argparse
import json
import math
import re
import sys

RAW = ["quality", "score", "runner_up", "wall_forward", "wall_reverse", "inside", "support",
       "faces", "conflict", "rival_conflict", "reverse_conflict", "dst_structure"]
NAMES = RAW[:8] + ["near_tie", "conflict_root", "rival_excluded", "clean", "walls_landed",
                   "reverse_conflict_root", "dst_structure"]


def model_inputs(raw):
    """As Confidence() in coordinator.cpp: the raw features, then how far past 0.7 of the
    winner's quality the best different answer comes (success falls steeply there), the root of
    the winner's open space on walls, how much of a near-tie the rival's larger conflict rules
    out, how close to none of the open space lies on walls, and the source's walls that land on
    destination walls of all of them (wall_forward counts those inside the destination only),
    the root of the destination's open space on the winner's source walls, and how much of the
    destination's walls lie on its lines."""
    x = raw[:8]
    conflict = raw[8]
    near_tie = max(0.0, x[2] - 0.7) / 0.3
    excluded = near_tie * ruled_out(raw)
    clean = max(0.0, 1 - conflict / 0.005)
    return x + [near_tie, math.sqrt(max(0.0, conflict)), excluded, clean, x[3] * x[5],
                math.sqrt(max(0.0, raw[10])), raw[11]]


def ruled_out(raw):
    """As Confidence(): how much less of the source's open space the winner lays on walls than
    its rival (0 without a rival or a conflict of the rival's)."""
    conflict, rival_conflict = raw[8], raw[9]
    return min(1.0, max(0.0, 1 - conflict / rival_conflict)) if rival_conflict > 0 else 0.0


def tie(raw):
    """As Confidence(): a rival as good as the winner, not ruled out by its open space (at least
    twice the winner's on walls), caps the confidence at 0.5 (never ok), whatever the model says."""
    return raw[2] >= 0.995 and ruled_out(raw) < 0.5


def records(paths):
    """(path, line number, record) of every pair in eval --out files, its features checked."""
    for path in paths:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                line = line.strip()
                if not line:
                    continue
                r = json.loads(line)
                if "features" not in r:
                    raise SystemExit(f"{path}:{n}: no features (an eval --out file of an older mapalign?)")
                if len(r["features"]) != len(RAW):
                    raise SystemExit(f"{path}:{n}: {len(r['features'])} features, not {len(RAW)} "
                                     "(an eval --out file of an older mapalign?)")
                yield path, n, r


def load(paths):
    rows = []
    for _, _, r in records(paths):
        x = r["features"]
        rows.append((model_inputs(x) if any(x) else [0.0] * len(NAMES),
                     bool(r["success"]), any(x) and tie(x)))
    return rows


def predict(w, x):
    if not x[1] > 0:  # as Confidence(): no region overlap at all is no alignment
        return 0.0
    z = w[0] + sum(wi * xi for wi, xi in zip(w[1:], x))
    return 1.0 / (1.0 + math.exp(-max(-60.0, min(60.0, z))))


def output(w, x, tied):
    """What the threshold is compared with: the model's output, at most 0.5 for a tie."""
    if not any(x):
        return 0.0
    return min(predict(w, x), 0.5) if tied else predict(w, x)


def solve(a, b):
    """Gaussian elimination with partial pivoting: a x = b."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        if abs(m[c][c]) < 1e-12:
            m[c][c] = 1e-12
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                for k in range(c, n + 1):
                    m[r][k] -= f * m[c][k]
    return [m[i][n] / m[i][i] for i in range(n)]


def fit(rows, l2):
    """The weights on the inputs as they are. The penalty is on the weights of the standardized
    inputs, so that it does not depend on each input's scale (a root of a small fraction or a
    count-like feature would otherwise be penalized out of proportion)."""
    d = len(NAMES)
    n = len(rows)
    mean = [sum(x[i] for x, _, _ in rows) / n for i in range(d)]
    sd = [math.sqrt(sum((x[i] - mean[i]) ** 2 for x, _, _ in rows) / n) or 1.0 for i in range(d)]
    std = [([(x[i] - mean[i]) / sd[i] for i in range(d)], y) for x, y, _ in rows]
    w = [0.0] * (d + 1)
    for _ in range(50):
        grad = [0.0] * (d + 1)
        hess = [[0.0] * (d + 1) for _ in range(d + 1)]
        for x, y in std:
            xs = [1.0] + x
            z = sum(wi * xi for wi, xi in zip(w, xs))
            p = 1.0 / (1.0 + math.exp(-max(-60.0, min(60.0, z))))
            for i in range(d + 1):
                grad[i] += (p - float(y)) * xs[i]
                for j in range(d + 1):
                    hess[i][j] += p * (1 - p) * xs[i] * xs[j]
        for i in range(1, d + 1):  # the bias is not penalized
            grad[i] += l2 * n * w[i]
            hess[i][i] += l2 * n
        step = solve(hess, grad)
        w = [wi - si for wi, si in zip(w, step)]
        if max(abs(s) for s in step) < 1e-9:
            break
    raw = [wi / sdi for wi, sdi in zip(w[1:], sd)]
    return [w[0] - sum(r * m for r, m in zip(raw, mean))] + raw


def auc(scored):
    scored = sorted(scored)
    rank_sum, right, i = 0.0, 0, 0
    while i < len(scored):
        j = i
        while j < len(scored) and scored[j][0] == scored[i][0]:
            j += 1
        mean_rank = (i + 1 + j) / 2
        for k in range(i, j):
            if scored[k][1]:
                rank_sum += mean_rank
                right += 1
        i = j
    wrong = len(scored) - right
    if right == 0 or wrong == 0:
        return float("nan")
    return (rank_sum - right * (right + 1) / 2) / (right * wrong)


def lowest_threshold(rows, w, precision):
    """The lowest threshold (in steps of 0.01) at which `precision` of the ok ones are right."""
    scored = [(output(w, x, tied), y) for x, y, tied in rows]
    for k in range(1, 100):
        t = k / 100
        ok = [y for c, y in scored if c >= t]
        if ok and sum(ok) >= precision * len(ok):
            return t
    return 0.99


def isotonic(points):
    """Pool-adjacent-violators: (model output, success) -> ascending (output, probability)."""
    blocks = []  # [sum of successes, count, lowest output, highest output]
    for x, y in sorted(points):
        blocks.append([float(y), 1, x, x])
        while len(blocks) > 1 and blocks[-2][0] / blocks[-2][1] >= blocks[-1][0] / blocks[-1][1]:
            b = blocks.pop()
            blocks[-1][0] += b[0]
            blocks[-1][1] += b[1]
            blocks[-1][3] = b[3]
    # The end blocks are all right (or all wrong) in a fit of any size, and a flat curve beyond
    # the last knot would make every answer there tie at 1, throwing away the model's order
    # among the surest answers (the AUC of the confidence fell to 0.92 on a check set where the
    # model output's was 0.98). So the ends are what n successes of n suggest, (n + 0.5) /
    # (n + 1), and end knots at outputs 0 and 1 keep the curve rising to 0 and 1.
    rates = [b[0] / b[1] for b in blocks]
    top, bottom = blocks[-1], blocks[0]
    if rates[-1] == 1 and (len(rates) == 1 or (top[1] + 0.5) / (top[1] + 1) > rates[-2]):
        rates[-1] = (top[1] + 0.5) / (top[1] + 1)
    if rates[0] == 0 and (len(rates) == 1 or 0.5 / (bottom[1] + 1) < rates[1]):
        rates[0] = 0.5 / (bottom[1] + 1)
    knots = [(round((b[2] + b[3]) / 2, 3), round(r, 4)) for b, r in zip(blocks, rates)]
    if knots[0][0] > 0 and knots[0][1] > 0:
        knots.insert(0, (0.0, 0.0))
    if knots[-1][0] < 1 and knots[-1][1] < 1:
        knots.append((1.0, 1.0))
    return knots


def calibrate(knots, p):
    """As Calibrated() in coordinator.cpp: piecewise linear, flat beyond the ends."""
    if p <= knots[0][0]:
        return knots[0][1]
    for (x0, y0), (x1, y1) in zip(knots, knots[1:]):
        if p <= x1:
            return y0 + (y1 - y0) * (p - x0) / (x1 - x0) if x1 > x0 else y1
    return knots[-1][1]


def read_confidence_block(path):
    """The weights and calibration knots of a textproto's `confidence { ... }` block."""
    with open(path) as f:
        text = f.read()
    block = re.search(r"^confidence\s*\{(.*?)^\}", text, re.S | re.M)
    if not block:
        raise SystemExit(f"{path}: no confidence block")
    values = {}
    for name in ("weights", "calibration"):
        m = re.search(name + r"\s*:\s*\[([^\]]*)\]", block.group(1))
        if not m:
            raise SystemExit(f"{path}: its confidence block has no {name}")
        values[name] = [float(v) for v in m.group(1).split(",") if v.strip()]
    knots = values["calibration"]
    return values["weights"], list(zip(knots[0::2], knots[1::2]))


def confidence(w, knots, raw):
    """As Confidence(): the calibrated model output, at most 0.5 for a tie; 0 without an
    estimate or without region overlap."""
    p = predict(w, model_inputs(raw)) if any(raw) else 0.0
    if not p > 0:
        return 0.0
    c = calibrate(knots, p)
    return min(c, 0.5) if tie(raw) else c


def verify(config, paths):
    """Whether every pair's confidence, recomputed from its features with `config`'s weights
    and calibration, is the one mapalign printed (the differences are printed)."""
    w, knots = read_confidence_block(config)
    if len(w) != len(NAMES) + 1:
        raise SystemExit(f"{config}: {len(w)} weights, the model has {len(NAMES) + 1}")
    checked, wrong = 0, 0
    for path, n, r in records(paths):
        mine = confidence(w, knots, r["features"])
        checked += 1
        if abs(mine - r["confidence"]) > 1e-9:
            wrong += 1
            print(f"{path}:{n}: {r['src']} -> {r['dst']}: mapalign {r['confidence']:.12g}, "
                  f"here {mine:.12g}")
    print(f"{checked} pairs, {wrong} differ")
    return wrong == 0 and checked > 0


def report(label, rows, w, threshold):
    scored = [(output(w, x, tied), y) for x, y, tied in rows]
    ok = [y for c, y in scored if c >= threshold]
    right = sum(y for _, y in scored)
    print(f"{label}: {len(rows)} pairs, {right} right; AUC {auc(scored):.3f}; at {threshold}: "
          f"{len(ok)} ok, {sum(ok)} right ({100 * sum(ok) / max(len(ok), 1):.1f}% of ok), "
          f"{sum(ok)}/{right} right ones kept ({100 * sum(ok) / max(right, 1):.1f}%)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fit", nargs="+")
    ap.add_argument("--verify", nargs="+", metavar=("CONFIG", "FILE"),
                    help="a config, then eval --out files: recompute their confidences")
    ap.add_argument("--check", nargs="*", default=[])
    ap.add_argument("--l2", type=float, default=0.01)
    ap.add_argument("--threshold", type=float, default=None,
                    help="default: the lowest at which --precision of the fitted ok are right")
    ap.add_argument("--precision", type=float, default=0.99)
    ap.add_argument("--precision-on", nargs="*", default=None,
                    help="the fitted files the threshold is chosen on (default: all of them)")
    a = ap.parse_args()
    if a.verify:
        if len(a.verify) < 2:
            ap.error("--verify takes a config and at least one eval --out file")
        sys.exit(0 if verify(a.verify[0], a.verify[1:]) else 1)
    if not a.fit:
        ap.error("--fit or --verify is required")
    rows = load(a.fit)
    w = fit([r for r in rows if any(r[0]) and not r[2]], a.l2)
    if a.threshold is None:
        a.threshold = lowest_threshold(load(a.precision_on) if a.precision_on else rows, w,
                                       a.precision)
    report("fitted on", rows, w, a.threshold)
    for path in a.check:
        report(f"check {path}", load([path]), w, a.threshold)
    knots = isotonic([(predict(w, x), y) for x, y, tied in rows if any(x) and not tied])
    # A knot at the threshold, so that the calibrated threshold keeps exactly the same answers.
    knots = sorted(set(knots + [(a.threshold, calibrate(knots, a.threshold))]))
    print("confidence {")
    print(f"  threshold: {calibrate(knots, a.threshold):.4g}  # the calibrated value of {a.threshold}")
    print("  weights: [" + ", ".join(f"{v:.4g}" for v in w) + "]")
    print("  calibration: [" + ", ".join(f"{x:.4g}, {y:.4g}" for x, y in knots) + "]")
    print("}")
    print("# " + ", ".join(["bias"] + NAMES))


if __name__ == "__main__":
    main()
