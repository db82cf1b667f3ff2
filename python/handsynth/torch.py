"""PyTorch datasets over handsynth: a generated directory, or poses synthesized on the fly.

Both yield the same items, one per view of a pose, a dict of tensors:

    depth             (1, H, W) float32, mm; background `background_depth` (default 0)
    normals           (3, H, W) float32, camera space; 0 background
    part              (H, W) int64, part ids (handsynth.part_names()); 0 background
    keypoints_2d      (21, 2) float32, pixels (NaN behind the camera)
    keypoints_camera  (21, 3) float32, mm
    keypoints_3d      (21, 3) float32, hand space, mm
    visible           (21,) bool
    intrinsics        (3, 3) float32;  extrinsics (4, 4) float32 (camera_from_hand)
    bbox              (4,) int64: x0, y0, x1, y1 (x1, y1 exclusive), -1 when out of view
    index, view       int64: the pose's global index and the view's number

HandDataset serves what the directory holds: every key above from EXR maps; from depth files
only (no EXR maps: the depth-only EXR, else the 16-bit PNG, in its 1 mm steps), depth without
normals and part; from a run that wrote no maps, the keypoint items: every key but depth,
normals and part (the manifest has each view's camera, keypoints, visibility and box whatever
maps were written).

HandDataset's normals are the files' (HALF by default: float32 holding half-precision values);
SynthesizedDataset's are the renderer's float32 (the same values rounded to half are the
file's). Keypoints are in the run's joint order (the manifest's; for SynthesizedDataset, the
Synthesizer's `joint_order`). Tensors are float32 for training; the exact float64 values are
in the manifest and in Synthesizer.render's arrays.
"""

import hashlib
import math
import os

import numpy as np
import torch
from torch.utils.data import Dataset, IterableDataset, get_worker_info

from . import readers
from ._handsynth import Synthesizer, camera_count, sample, set_num_threads

DEFAULT_SPLITS = {"train": 0.8, "val": 0.1, "test": 0.1}


def split_of(index, splits=None, seed=0):
    """The named split of pose `index`: a hash of (seed, index) mapped to [0, 1) and cut at
    the splits' cumulative fractions (in their given order). Depends only on the pose, so it
    is the same for any directory size, shard layout or worker; every view of a pose lands in
    the same split (no pose leaks between splits)."""
    splits = DEFAULT_SPLITS if splits is None else splits
    digest = hashlib.blake2b(f"{seed}:{index}".encode(), digest_size=8).digest()
    u = int.from_bytes(digest, "little") / 2.0**64
    total = sum(splits.values())
    edge = 0.0
    for name, fraction in splits.items():
        edge += fraction / total
        if u < edge:
            return name
    return list(splits)[-1]


def _item(depth, normals, part, kp2, kpc, kp3, visible, intrinsics, extrinsics, bbox, index,
          view, background_depth):
    item = {}
    if depth is not None:
        depth = np.array(depth, dtype=np.float32, copy=True)
        depth[~np.isfinite(depth)] = background_depth
        item["depth"] = torch.from_numpy(depth)[None]
    if normals is not None:
        item["normals"] = torch.from_numpy(np.ascontiguousarray(
            np.moveaxis(np.asarray(normals, dtype=np.float32), -1, 0)))
    if part is not None:
        item["part"] = torch.from_numpy(np.asarray(part, dtype=np.int64))
    item.update({
        "keypoints_2d": torch.from_numpy(np.asarray(kp2, dtype=np.float32)),
        "keypoints_camera": torch.from_numpy(np.asarray(kpc, dtype=np.float32)),
        "keypoints_3d": torch.from_numpy(np.asarray(kp3, dtype=np.float32)),
        "visible": torch.from_numpy(np.asarray(visible, dtype=bool)),
        "intrinsics": torch.from_numpy(np.asarray(intrinsics, dtype=np.float32)),
        "extrinsics": torch.from_numpy(np.asarray(extrinsics, dtype=np.float32)),
        "bbox": torch.from_numpy(np.asarray(bbox, dtype=np.int64)),
        "index": torch.tensor(index, dtype=torch.int64),
        "view": torch.tensor(view, dtype=torch.int64),
    })
    return item


# Where HandDataset's items take their maps from, best first: a view key of the manifest and
# what it gives.
_MAP_SOURCES = (("file", "exr"), ("depth_exr", "depth-exr"), ("depth_png16", "png16"))


class HandDataset(Dataset):
    """A map-style dataset over a directory ``handsynth generate`` wrote (merged shards, or the
    shards' manifests side by side, included).

    split: None (every pose) or a name of `splits` ({name: fraction}, default train 0.8, val
    0.1, test 0.1), assigned per pose by split_of(index, splits, split_seed). views: None
    (every view) or a list of view numbers. Only the manifest is read here; each item opens
    and closes its map file, so the dataset is safe to use with num_workers > 0.

    `maps` says what the items hold, from the best source every view has: "exr" (EXR maps:
    depth, normals, part), "depth-exr" or "png16" (the depth alone, as a one-channel EXR or a
    16-bit PNG in mm: depth without normals or part) or "none" (no map files: keypoints,
    cameras and boxes only). A directory whose records have no views raises ValueError rather
    than giving 0 items.
    """

    def __init__(self, out_dir, split=None, splits=None, split_seed=0, views=None,
                 background_depth=0.0):
        self.out_dir = out_dir
        self.background_depth = float(background_depth)
        self.splits = DEFAULT_SPLITS if splits is None else dict(splits)
        if split is not None and split not in self.splits:
            raise ValueError(f"split {split!r}: not one of {sorted(self.splits)}")
        records = readers.read_manifest(out_dir)
        if records and not any(record.get("views") for record in records):
            raise ValueError(f"{out_dir}: the manifest's records have no views (no cameras, "
                             "keypoints or boxes per view): nothing to serve")
        all_views = [view for record in records for view in record.get("views", [])]
        self.maps = "none"
        for key, name in _MAP_SOURCES:
            if all_views and all(key in view for view in all_views):
                self.maps = name
                break
        self.items = []
        self.records = {}
        for record in records:
            if split is not None and split_of(record["index"], self.splits, split_seed) != split:
                continue
            for v in range(len(record.get("views", []))):
                if views is not None and v not in views:
                    continue
                self.items.append((record["index"], v))
            self.records[record["index"]] = record

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        index, v = self.items[i]
        record = self.records[index]
        view = record["views"][v]
        depth = normals = part = None
        if self.maps == "exr":
            maps = readers.read_maps(f"{self.out_dir}/{view['file']}")
            depth, normals, part = maps["depth"], maps["normals"], maps["part"]
        elif self.maps == "depth-exr":
            depth = readers.read_depth_exr(f"{self.out_dir}/{view['depth_exr']}")
        elif self.maps == "png16":
            depth = readers.read_depth_png16(f"{self.out_dir}/{view['depth_png16']}")
        cam = view["camera"]
        intrinsics = [[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]]
        extrinsics = np.asarray(cam["camera_from_hand"], dtype=np.float64).reshape(4, 4)
        kp2 = [[math.nan, math.nan] if p is None else p for p in view["keypoints_2d"]]
        bbox = view["bbox"] if view["bbox"] is not None else [-1, -1, -1, -1]
        return _item(depth, normals, part, kp2, view["keypoints_camera"],
                     record["keypoints_hand"], view["visible"], intrinsics, extrinsics, bbox,
                     index, v, self.background_depth)


class SynthesizedDataset(IterableDataset):
    """Samples synthesized on the fly, no disk in between: an IterableDataset of `length`
    items (poses x views) per epoch.

    Poses are drawn by handsynth.sample (mode, seed, sampler options in `sampler`), rendered
    by a Synthesizer (its keyword arguments in `synthesizer`: profile, tess, backend, hand,
    joint_order) with Synthesizer.render's camera options in `render` (cameras, size, views,
    camera_setup, fit, min_pixels, camera_seed). Pose k is sample k of `seed`, the pose of
    global index k (its sampled cameras and side depend on k), so an item equals what
    ``generate --sample`` writes for pose k.

    Workers: the poses of an epoch are cut into blocks of `block` consecutive samples; worker
    w of W takes blocks w, w + W, w + 2W, ...: disjoint, and reproducible from (seed, worker,
    index). set_epoch(e) moves to the next `poses_per_epoch` samples (new poses each epoch).
    The Synthesizer is made inside each worker on first use (nothing is opened before the
    fork); each worker runs `threads_per_worker` oneTBB threads (default 1; 0 = all cores).
    """

    def __init__(self, length, seed=0, mode="prior", sampler=None, synthesizer=None,
                 render=None, block=16, threads_per_worker=1, background_depth=0.0):
        self.seed = int(seed)
        self.mode = mode
        self.sampler = dict(sampler or {})
        self.synthesizer = dict(synthesizer or {})
        self.render = dict(render or {})
        self.block = int(block)
        self.threads_per_worker = threads_per_worker
        self.background_depth = float(background_depth)
        self.epoch = 0
        self._synth = None
        self._synth_pid = None
        views = int(self.render.get("views", 0))
        if views <= 0:
            views = camera_count(self.render.get("cameras", "back"))
        self.views_per_pose = views
        self.poses_per_epoch = -(-int(length) // views)
        self.length = int(length)

    def set_epoch(self, epoch):
        self.epoch = int(epoch)

    def __len__(self):
        return self.length

    def _synthesizer(self):
        # One per process: a Synthesizer inherited through fork (the parent iterated first)
        # would carry the parent's OpenCL and thread state into the worker.
        if self._synth is None or self._synth_pid != os.getpid():
            self._synth = Synthesizer(**self.synthesizer)
            self._synth_pid = os.getpid()
        return self._synth

    def blocks(self, worker=0, workers=1):
        """The (first, count) sample ranges worker `worker` of `workers` renders this epoch."""
        start = self.epoch * self.poses_per_epoch
        nblocks = -(-self.poses_per_epoch // self.block)
        for b in range(worker, nblocks, workers):
            first = b * self.block
            count = min(self.block, self.poses_per_epoch - first)
            yield start + first, count

    def __iter__(self):
        info = get_worker_info()
        worker, workers = (0, 1) if info is None else (info.id, info.num_workers)
        if info is not None:
            set_num_threads(self.threads_per_worker)
        synth = self._synthesizer()
        start = self.epoch * self.poses_per_epoch
        for first, count in self.blocks(worker, workers):
            drawn = sample(count, mode=self.mode, seed=self.seed, first=first, **self.sampler)
            out = synth.render(drawn["poses"], shapes=drawn["shapes"], first_index=first,
                               side_seed=self.seed, **self.render)
            for i in range(count):
                for v in range(out["depth"].shape[1]):
                    if (first + i - start) * self.views_per_pose + v >= self.length:
                        return
                    yield _item(out["depth"][i, v], out["normals"][i, v], out["part"][i, v],
                                out["keypoints_2d"][i, v], out["keypoints_camera"][i, v],
                                out["keypoints_3d"][i], out["visible"][i, v],
                                out["intrinsics"][i, v], out["extrinsics"][i, v],
                                out["bbox"][i, v], first + i, v, self.background_depth)
