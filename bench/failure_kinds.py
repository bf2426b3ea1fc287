#!/usr/bin/env python3
"""Sorts the wrong answers of `mapalign eval --out` files into kinds, per environment.

usage: failure_kinds.py GT_DIR RESULTS.jsonl [GT_DIR RESULTS.jsonl ...]

A wrong estimate with the truth's scale (within 3 %) and rotation (within 1.5 deg, or off by
a quarter or half turn) is a *shift*: the source placed on another part of the destination
that looks the same (in a building of identical rooms, one room period along; in a symmetric
one, turned). Only the picture can say whether that was avoidable: in a crop with no end of
the building in it, no method can tell. The others are *misfits* (wrong scale or angle), and
*none* where nothing was estimated.
"""
import json
import math
import sys


def kind(estimate, truth):
    a = math.atan2(estimate[1][0], estimate[0][0]) - math.atan2(truth[1][0], truth[0][0])
    turn = (math.degrees(a) + 180) % 360 - 180
    scale = math.hypot(estimate[0][0], estimate[1][0]) / math.hypot(truth[0][0], truth[1][0])
    off = min(abs(turn), abs(abs(turn) - 90), abs(abs(turn) - 180))
    return "shift" if abs(scale - 1) < 0.03 and off < 1.5 else "misfit"


def main(args):
    if len(args) < 2 or len(args) % 2:
        sys.exit(__doc__)
    for gt_dir, results in zip(args[::2], args[1::2]):
        with open(gt_dir.rstrip("/") + "/gt.json") as f:
            pairs = json.load(f)["pairs"]
        table = {}
        for line in open(results):
            r = json.loads(line)
            row = table.setdefault(r.get("env", ""), {"pairs": 0, "right": 0, "shift": 0,
                                                       "misfit": 0, "none": 0})
            row["pairs"] += 1
            if r["success"]:
                row["right"] += 1
            elif not r.get("matrix") or not any(r.get("features", [1])):
                row["none"] += 1
            else:
                row[kind(r["matrix"], pairs[r["src"] + "->" + r["dst"]]["matrix"])] += 1
        for env, row in sorted(table.items()):
            print(f"{results} {env}: " + ", ".join(f"{k} {v}" for k, v in row.items()))


if __name__ == "__main__":
    main(sys.argv[1:])
