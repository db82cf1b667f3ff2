#!/usr/bin/env python3
"""Generate a deterministic batch of hand poses from the named gestures.

Each pose picks two different gestures from gestures.csv, interpolates
between them by a random t in [0, 1], adds small Gaussian jitter to every
finger and thumb DOF, clamps every value to the joint limits of
profiles/default.json and each coupled DOF (the DIPs) to its coupled limit
(a little below it, so that the 3-decimal values stay inside), and sets a random global rotation (rot_x, rot_y,
rot_z each uniform in [-30, 30] degrees) with zero translation.

With --handsynth PROGRAM, every pose is measured by that program (its manifest's
penetration_mm, the measure `sample` rejects by) and a pose deeper than
--max-penetration mm (default 1) is drawn again between the same two gestures
(new t and jitter, from a generator seeded by (seed, pose index, attempt)), up
to 32 times; the least penetrating draw is kept if none passes (reported).

Standard library only; the same --count/--seed (and program) always gives
byte-identical output.

    python3 data/make_poses.py --count 1000 --seed 2026 --out data/poses.csv \
        --handsynth build/handsynth
"""

import argparse
import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile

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


def draw_between(rng, a, b, limits, coupled):
    """One pose between gestures a and b: t and the jitter from rng."""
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
    return pose


def make_poses(gestures, limits, coupled, count, seed):
    """(id, pose, a, b) per pose: the first draw of each, from one generator."""
    rng = random.Random(seed)
    poses = []
    for i in range(count):
        (name_a, a), (name_b, b) = rng.sample(gestures, 2)
        pose = draw_between(rng, a, b, limits, coupled)
        poses.append((f"p{i:06d}-{name_a}-{name_b}", pose, a, b))
    return poses


def csv_text(rows):
    lines = [",".join(["id"] + DOFS)]
    for pid, pose in rows:
        lines.append(",".join([pid] + [fmt(pose[d]) for d in DOFS]))
    return "\n".join(lines) + "\n"


def measure(program, rows):
    """penetration_mm of each (id, pose) as `program generate` measures it."""
    tmp = tempfile.mkdtemp(prefix="make_poses.")
    try:
        path = os.path.join(tmp, "poses.csv")
        with open(path, "w", newline="", encoding="utf-8") as f:
            f.write(csv_text(rows))
        out = os.path.join(tmp, "run")
        subprocess.run([program, "generate", "--poses", path, "--maps", "none", "--mesh", "none",
                        "--out", out], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        depth = {}
        with open(os.path.join(out, "manifest.jsonl"), encoding="utf-8") as f:
            for line in f:
                record = json.loads(line)
                depth[record["index"]] = float(record["penetration_mm"])
        return [depth[i] for i in range(len(rows))]
    finally:
        shutil.rmtree(tmp)


def redraw_penetrating(program, poses, limits, coupled, seed, max_mm, attempts=32):
    """Poses deeper than max_mm drawn again between their two gestures (see above)."""
    rows = [(pid, pose) for pid, pose, _, _ in poses]
    depth = measure(program, rows)
    best = {i: (depth[i], rows[i][1]) for i in range(len(rows)) if depth[i] > max_mm}
    first_over = len(best)
    for attempt in range(1, attempts + 1):
        todo = sorted(i for i, (d, _) in best.items() if d > max_mm)
        if not todo:
            break
        trial = []
        for i in todo:
            rng = random.Random(f"{seed}:{i}:{attempt}")
            trial.append((rows[i][0], draw_between(rng, poses[i][2], poses[i][3], limits, coupled)))
        for i, d, (_, pose) in zip(todo, measure(program, trial), trial):
            if d < best[i][0]:
                best[i] = (d, pose)
    for i, (_, pose) in best.items():
        rows[i] = (rows[i][0], pose)
    left = sum(1 for d, _ in best.values() if d > max_mm)
    print(f"make_poses: {first_over} of {len(rows)} first draws over {max_mm} mm, drawn again; "
          f"{left} left over", file=sys.stderr)
    return rows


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
    ap.add_argument("--handsynth", help="program measuring each pose's interpenetration; "
                    "poses deeper than --max-penetration are drawn again (see above)")
    ap.add_argument("--max-penetration", type=float, default=1.0,
                    help="with --handsynth: mm (default 1)")
    args = ap.parse_args(argv)
    if args.count < 1:
        ap.error("--count must be at least 1")

    limits = load_limits(args.profile)
    coupled = load_coupled(args.profile)
    gestures = load_gestures(args.gestures, limits, coupled)
    poses = make_poses(gestures, limits, coupled, args.count, args.seed)
    if args.handsynth:
        rows = redraw_penetrating(args.handsynth, poses, limits, coupled, args.seed,
                                  args.max_penetration)
    else:
        rows = [(pid, pose) for pid, pose, _, _ in poses]
    with open(args.out, "w", newline="", encoding="utf-8") as f:
        f.write(csv_text(rows))


if __name__ == "__main__":
    main()
