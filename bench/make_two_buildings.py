#!/usr/bin/env python3
"""Builds a set of pairs that have no right answer: each source with a map of another building.

usage: make_two_buildings.py SET OUT

SET is a directory with a gt.json (as make_pairs, make_grown or ../shared/halmstad write them);
OUT gets a gt.json of the same pairs, each source now paired with the destination of another
environment ("env"), and a `maps` link to SET's maps. Destinations are dealt round-robin over the
other environments and over each one's distinct destinations, so that every building is seen;
a source dealt the same destination twice (a set of grown maps pairs one source with several
maps of its own building) is one pair.
Every answer on such a pair is wrong, which is what the confidence must say: `mapalign eval
--gt OUT/gt.json` counts the `ok` ones (the "right" count is 0 unless a transform happens to
meet the original pair's keypoints), and bench/fit_confidence.py fits on them as failures.
"""
import json
import os
import sys


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__.split("\n\n")[1])
    source, out = sys.argv[1], sys.argv[2]
    with open(os.path.join(source, "gt.json")) as f:
        gt = json.load(f)
    pairs = list(gt["pairs"].values())
    destinations = {}
    for p in pairs:
        destinations.setdefault(p["env"], set()).add(p["dst"])
    destinations = {env: sorted(d) for env, d in destinations.items()}
    envs = sorted(destinations)
    if len(envs) < 2:
        raise SystemExit(f"{source}/gt.json: every pair is of env {envs[0]!r}: no other building")
    crossed = {}
    for i, p in enumerate(pairs):
        others = [e for e in envs if e != p["env"]]
        env = others[i % len(others)]
        dst = destinations[env][(i // len(others)) % len(destinations[env])]
        crossed[p["src"] + "->" + dst] = dict(p, dst=dst, kind="two buildings")
    os.makedirs(out, exist_ok=True)
    maps = os.path.join(out, "maps")
    if not os.path.exists(maps):
        os.symlink(os.path.abspath(os.path.join(source, "maps")), maps)
    gt_out = dict(gt, pairs=crossed)
    gt_out["generator"] = gt.get("generator", source) + " (two buildings)"
    with open(os.path.join(out, "gt.json"), "w") as f:
        json.dump(gt_out, f)
    print(f"{out}/gt.json: {len(crossed)} pairs of {len(envs)} buildings "
          f"({len(pairs) - len(crossed)} repeated ones kept once)")


if __name__ == "__main__":
    main()
