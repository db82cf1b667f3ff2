"""Readers for what ``handsynth generate`` writes (docs/conventions.md "Outputs").

- read_manifest(out_dir): the per-pose records of manifest.jsonl (and of unmerged shards'
  manifest-shard-*.jsonl), in pose order; a torn last line (a killed run) is not a record.
- read_maps(path): an EXR map file by channel name: depth Z, normals N.X N.Y N.Z, part, with
  the camera and pose attributes.
- read_depth_png16(path): the 16-bit PNG depth as millimetres.
- read_depth_exr(path): the depth-only EXR (channel Y) as millimetres.
- read_batch(out_dir, stem): a batched .npy array (vertices, normals, faces, ...).
- read_run_record(out_dir): dataset.json / run.json.

Nothing here keeps a file open between calls (safe to use before a DataLoader forks).
"""

import glob
import json
import os

import numpy as np

from . import _handsynth

# The 16-bit PNG depth's millimetres per unit (host/sinks/sinks.h kPng16DepthScaleMm).
PNG16_DEPTH_SCALE_MM = 1.0
_PREFIX = "handsynth:"


def _manifest_paths(out_dir):
    single = os.path.join(out_dir, "manifest.jsonl")
    shards = sorted(glob.glob(os.path.join(out_dir, "manifest-shard-*-of-*.jsonl")))
    paths = ([single] if os.path.exists(single) else []) + shards
    if not paths:
        raise FileNotFoundError(f"{out_dir}: no manifest.jsonl (not a handsynth output directory)")
    return paths


def read_manifest(out_dir):
    """Every complete record of the run in `out_dir`, sorted by pose index (a list of dicts).

    A line without its newline (a run killed mid-append) is dropped, as the README says
    readers must; a malformed complete line raises ValueError naming file and line.
    """
    records = {}
    for path in _manifest_paths(out_dir):
        with open(path, "rb") as f:
            data = f.read()
        lines = data.split(b"\n")
        # The part after the last newline is a torn tail (or empty): not a record.
        for number, line in enumerate(lines[:-1], start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}: line {number}: not a JSON record ({e})") from None
            records[record["index"]] = record
    return [records[k] for k in sorted(records)]


def read_run_record(out_dir, name="dataset.json"):
    """The run's record in `out_dir`: `name` "dataset.json" (conventions and how the poses
    were made) or "run.json" (what decides the outputs' bytes)."""
    with open(os.path.join(out_dir, name), encoding="utf-8") as f:
        return json.load(f)


def read_maps(path):
    """One view's maps from the EXR file at `path` written by ``generate``
    (maps/<index>_<camera>.exr).

    Returns a dict: depth (H, W) float32 mm (+inf background), normals (H, W, 3) in camera
    space (float16 as stored by default, float32 with --float-normals; 0 background), part
    (H, W) uint32 (part_names(), 0 background), fx, fy, cx, cy, camera_from_hand (4, 4),
    pose_index, pose_id, profile, view, and `attributes` (every header attribute by name);
    from a run with a depth sensor (``generate --sensor``) also depth_sensor (H, W) float32 mm,
    0 where the sensor measured nothing (channel Z.sensor); from a run with an object
    (``generate --object``) also part_amodal (H, W) uint32, the hand's part map with nothing
    occluding it (channel part.amodal).
    """
    image = _handsynth.read_exr(os.fspath(path))
    ch = image["channels"]
    attrs = image["attributes"]
    out = {
        "depth": ch["Z"],
        "normals": np.stack([ch["N.X"], ch["N.Y"], ch["N.Z"]], axis=-1),
        "part": ch["part"],
        "attributes": attrs,
    }
    if "Z.sensor" in ch:
        out["depth_sensor"] = ch["Z.sensor"]
    if "part.amodal" in ch:
        out["part_amodal"] = ch["part.amodal"]
    for key, value in attrs.items():
        # handsynth:depth and handsynth:normals describe the maps in words: they stay in
        # `attributes` only.
        if key.startswith(_PREFIX) and key[len(_PREFIX):] not in out:
            out[key[len(_PREFIX):]] = value
    return out


def read_depth_exr(path):
    """The depth-only EXR at `path` (maps/<index>_<camera>_depth.exr, ``maps="depth-exr"``):
    its one channel Y, float32 millimetres, +inf background; the same values as read_maps'
    depth."""
    image = _handsynth.read_exr(os.fspath(path))
    if "Y" not in image["channels"]:
        raise ValueError(f"{path}: no channel Y (not a handsynth depth-only EXR)")
    return image["channels"]["Y"]


def read_depth_png16(path):
    """The 16-bit PNG depth at `path` (maps/<index>_<camera>_depth.png) as float32
    millimetres, +inf where the file holds 0 (background, or beyond 65,535 units)."""
    units = _handsynth.read_png16(os.fspath(path))
    depth = units.astype(np.float32) * np.float32(PNG16_DEPTH_SCALE_MM)
    depth[units == 0] = np.inf
    return depth


def read_batch(out_dir, stem):
    """A batched array of a ``--mesh npy`` run in `out_dir`: stem is "vertices", "normals"
    (N, V, 3), "faces", "faces_left" (F, 3) or "part_ids" (V,). Unmerged shards' arrays
    (<stem>-shard-*.npy) are concatenated in shard order for the per-pose ones."""
    single = os.path.join(out_dir, stem + ".npy")
    if os.path.exists(single):
        return np.load(single)
    shards = sorted(glob.glob(os.path.join(out_dir, stem + "-shard-*-of-*.npy")))
    if not shards:
        raise FileNotFoundError(f"{out_dir}: no {stem}.npy")
    if stem in ("vertices", "normals"):
        return np.concatenate([np.load(p) for p in shards])
    return np.load(shards[0])
