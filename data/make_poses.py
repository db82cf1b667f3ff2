#!/usr/bin/env python3
"""Generate a deterministic batch of hand poses from the named gestures.

Each pose picks two different gestures from gestures.csv, interpolates
between them by a random t in [0, 1], adds small Gaussian jitter to every
finger and thumb DOF, clamps every value to the joint limits of
profiles/default.json and each coupled DOF (the DIPs) to its coupled limit
(a little below it, so that the 3-decimal values stay inside), and sets a random global rotation (rot_x, rot_y,
rot_z each uniform in [-30, 30] degrees) with zero translation.

Standard library only; the same --count/--seed always gives byte-identical
output.

    python3 data/make_poses.py --count 1000 --seed 2026 --out data/poses.csv
"""

import argparse
import csv
import json
import math
import os
import random
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

FINGERS = ("index", "middle", "ring", "little")
DOFS = (
    [f"{f}_{j}" for f in FINGERS for j in ("mcp_flex", "mcp_abd", "pip_flex", "dip_flex")]
    + ["thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp_flex", "thumb_ip_flex"]
    + ["rot_x", "rot_y", "rot_z", "tx", "ty", "tz"]
)
ARTICULATION = DOFS[:20]           # finger and thumb joints: interpolated and jittered
ROTATION = ("rot_x", "rot_y", "rot_z")
TRANSLATION = ("tx", "ty", "tz")

JITTER_SIGMA_DEG = 2.5             # per-DOF Gaussian jitter (degrees)
ROT_RANGE_DEG = 30.0               # global rotation uniform in [-ROT_RANGE_DEG, ROT_RANGE_DEG]


def load_limits(path):
    with open(path, encoding="utf-8") as f:
        limits = json.load(f)["limits"]
    missing = [d for d in DOFS if d not in limits]
    if missing:
        sys.exit(f"{path}: no limits for {', '.join(missing)}")
    return {d: (float(limits[d][0]), float(limits[d][1])) for d in DOFS}


def load_coupled(path):
    """The profile's coupled limits: (dof, by, [(by value, upper limit), ...]) each."""
    with open(path, encoding="utf-8") as f:
        coupled = json.load(f).get("coupled_limits", [])
    return [(c["dof"], c["by"], [(float(x), float(y)) for x, y in c["upper"]]) for c in coupled]


def coupled_upper(points, x):
    """Piecewise linear in x through the points, constant beyond the ends
    (hs::CoupledLimit::upperAt)."""
    if x <= points[0][0]:
        return points[0][1]
    if x >= points[-1][0]:
        return points[-1][1]
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return points[-1][1]


def load_gestures(path, limits, coupled):
    gestures = []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        expected = ["id"] + DOFS
        if header != expected:
            sys.exit(f"{path}: header must be id + the 26 DOFs in canonical order")
        for row_no, row in enumerate(reader, start=1):
            values = {}
            for d in DOFS:
                v = float(row[d])
                lo, hi = limits[d]
                if not lo <= v <= hi:
                    sys.exit(f"{path}: row {row_no} ({row['id']}): {d}={v} outside [{lo}, {hi}]")
                values[d] = v
            for d, by, points in coupled:
                up = min(limits[d][1], coupled_upper(points, values[by]))
                if values[d] > up:
                    sys.exit(f"{path}: row {row_no} ({row['id']}): {d}={values[d]} above its "
                             f"coupled limit {up:.3f} at {by}={values[by]}")
            gestures.append((row["id"], values))
    if len(gestures) < 2:
        sys.exit(f"{path}: need at least two gestures")
    return gestures


def clamp(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


def fmt(v):
    s = f"{v:.3f}"
    return "0.000" if s == "-0.000" else s


def make_poses(gestures, limits, coupled, count, seed):
    rng = random.Random(seed)
    poses = []
    for i in range(count):
        (name_a, a), (name_b, b) = rng.sample(gestures, 2)
        t = rng.random()
        pose = {}
        for d in ARTICULATION:
            v = a[d] + t * (b[d] - a[d]) + rng.gauss(0.0, JITTER_SIGMA_DEG)
            pose[d] = clamp(v, *limits[d])
        for d in ROTATION:
            pose[d] = clamp(rng.uniform(-ROT_RANGE_DEG, ROT_RANGE_DEG), *limits[d])
        for d in TRANSLATION:
            pose[d] = clamp(0.0, *limits[d])
        # A coupled DOF down to its coupled limit at the written (3-decimal) value of its
        # `by` DOF, 0.001 below it so that rounding cannot take it over.
        for d, by, points in coupled:
            up = min(limits[d][1], coupled_upper(points, float(fmt(pose[by]))))
            if pose[d] > up:
                pose[d] = max(limits[d][0], math.floor(up * 1000 - 1) / 1000)
        poses.append((f"p{i:06d}-{name_a}-{name_b}", pose))
    return poses


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=1000, help="number of poses (default 1000)")
    ap.add_argument("--seed", type=int, default=2026, help="random seed (default 2026)")
    ap.add_argument("--out", default=os.path.join(HERE, "poses.csv"),
                    help="output CSV (default: poses.csv next to this script)")
    ap.add_argument("--gestures", default=os.path.join(HERE, "gestures.csv"),
                    help="gesture CSV (default: gestures.csv next to this script)")
    ap.add_argument("--profile", default=os.path.join(HERE, "profiles", "default.json"),
                    help="profile whose limits are used (default: profiles/default.json)")
    args = ap.parse_args(argv)
    if args.count < 1:
        ap.error("--count must be at least 1")

    limits = load_limits(args.profile)
    coupled = load_coupled(args.profile)
    gestures = load_gestures(args.gestures, limits, coupled)
    poses = make_poses(gestures, limits, coupled, args.count, args.seed)

    lines = [",".join(["id"] + DOFS)]
    for pid, pose in poses:
        lines.append(",".join([pid] + [fmt(pose[d]) for d in DOFS]))
    with open(args.out, "w", newline="", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
