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
    side              int64: 0 a right hand, 1 a left hand (hand="left"/"both")
    dofs              (26,) float32: the pose (file units: degrees, mm; handsynth.dofs())
    shape             (12,) float32: the hand-shape factors (handsynth.shape_factors();
                      all 1 for the mean shape)

and, from a run or a render with a depth sensor (``generate --sensor``, render={"sensor": ...}):

    depth_sensor      (1, H, W) float32, mm: what the sensor measured; 0 where it measured
                      nothing (holes, shadows, range, background)
    valid             (1, H, W) bool: depth_sensor > 0

and, with an object in the scene (``generate --object``, render={"object": ...}):

    part_amodal       (H, W) int64: the hand's part ids with nothing occluding it (the
                      object's pixels in `part` have their own id, one past the background
                      surface's)

`transform`: a callable applied to each item (the dict) before it is yielded / returned.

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

from . import Synthesizer, _size, dofs, readers, sample, shape_factors
from ._handsynth import camera_count, defaults, set_num_threads

DEFAULT_SPLITS = {"train": 0.8, "val": 0.1, "test": 0.1}
# The sampler's and the renderer's defaults (the C++ option structs'), as handsynth.sample and
# Synthesizer.render take them.
_SAMPLE = defaults()["sample"]
_RENDER = defaults()["Synthesizer.render"]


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
          view, background_depth, left, pose, shape, depth_sensor=None, part_amodal=None):
    item = {}
    if depth is not None:
        depth = np.array(depth, dtype=np.float32, copy=True)
        depth[~np.isfinite(depth)] = background_depth
        item["depth"] = torch.from_numpy(depth)[None]
    if depth_sensor is not None:
        depth_sensor = np.array(depth_sensor, dtype=np.float32, copy=True)
        item["depth_sensor"] = torch.from_numpy(depth_sensor)[None]
        item["valid"] = torch.from_numpy(depth_sensor > 0)[None]
    if normals is not None:
        item["normals"] = torch.from_numpy(np.ascontiguousarray(
            np.moveaxis(np.asarray(normals, dtype=np.float32), -1, 0)))
    if part is not None:
        item["part"] = torch.from_numpy(np.asarray(part, dtype=np.int64))
    if part_amodal is not None:
        item["part_amodal"] = torch.from_numpy(np.asarray(part_amodal, dtype=np.int64))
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
        "side": torch.tensor(1 if left else 0, dtype=torch.int64),
        "dofs": torch.from_numpy(np.array(pose, dtype=np.float32, copy=True)),
        "shape": torch.from_numpy(np.array(shape, dtype=np.float32, copy=True)),
    })
    return item


# Where HandDataset's items take their maps from, best first: a view key of the manifest and
# what it gives.
_MAP_SOURCES = (("file", "exr"), ("depth_exr", "depth-exr"), ("depth_png16", "png16"))


class HandDataset(Dataset):
    """A map-style dataset over `out_dir`, a directory ``handsynth generate`` wrote (merged
    shards, or the shards' manifests side by side, included).

    split: None (every pose) or a name of `splits` ({name: fraction}, default train 0.8, val
    0.1, test 0.1), assigned per pose by split_of(index, splits, split_seed). views: None
    (every view) or a list of view numbers. Only the manifest is read here; each item opens
    and closes its map file, so the dataset is safe to use with num_workers > 0. transform: a
    callable applied to each item. background_depth: the depth of pixels without the hand.

    `maps` says what the items hold, from the best source every view has: "exr" (EXR maps:
    depth, normals, part), "depth-exr" or "png16" (the depth alone, as a one-channel EXR or a
    16-bit PNG in mm: depth without normals or part) or "none" (no map files: keypoints,
    cameras and boxes only). A directory whose records have no views raises ValueError rather
    than giving 0 items.
    """

    def __init__(self, out_dir, split=None, splits=None, split_seed=0, views=None,
                 background_depth=0.0, transform=None):
        if transform is not None and not callable(transform):
            raise TypeError(f"transform: expected a callable, got {type(transform).__name__}")
        self.transform = transform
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
        depth = normals = part = depth_sensor = part_amodal = None
        if self.maps == "exr":
            maps = readers.read_maps(f"{self.out_dir}/{view['file']}")
            depth, normals, part = maps["depth"], maps["normals"], maps["part"]
            depth_sensor = maps.get("depth_sensor")
            part_amodal = maps.get("part_amodal")
        if depth_sensor is None and "depth_sensor_png16" in view:  # in 1 mm steps
            depth_sensor = readers.read_depth_png16(
                f"{self.out_dir}/{view['depth_sensor_png16']}").astype(np.float32)
            depth_sensor[~np.isfinite(depth_sensor)] = 0  # the reader's +inf: not measured
        elif self.maps == "depth-exr":
            depth = readers.read_depth_exr(f"{self.out_dir}/{view['depth_exr']}")
        elif self.maps == "png16":
            depth = readers.read_depth_png16(f"{self.out_dir}/{view['depth_png16']}")
        cam = view["camera"]
        intrinsics = [[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]]
        extrinsics = np.asarray(cam["camera_from_hand"], dtype=np.float64).reshape(4, 4)
        kp2 = [[math.nan, math.nan] if p is None else p for p in view["keypoints_2d"]]
        bbox = view["bbox"] if view["bbox"] is not None else [-1, -1, -1, -1]
        pose = [record["dofs"][name] for name in dofs()]
        shape = record.get("shape")
        factors = [1.0 if shape is None else shape[name[len("shape_"):]]
                   for name in shape_factors()]
        item = _item(depth, normals, part, kp2, view["keypoints_camera"],
                     record["keypoints_hand"], view["visible"], intrinsics, extrinsics, bbox,
                     index, v, self.background_depth, record.get("side", "right") == "left",
                     pose, factors, depth_sensor, part_amodal)
        return item if self.transform is None else self.transform(item)


_RENDER_KEYS = {"cameras", "size", "height", "width", "views", "camera_setup", "fit",
                "min_pixels", "camera_seed", "sensor", "sensor_seed", "background", "arm",
                "object", "grasp", "hands"}
_MODES = ("uniform", "prior", "gestures", "sequence")


class SynthesizedDataset(IterableDataset):
    """Samples synthesized on the fly, no disk in between: an IterableDataset of `length`
    items (poses x views) per epoch.

    Poses are drawn by handsynth.sample (mode, seed, sampler options in `sampler`), rendered
    by a Synthesizer (its keyword arguments in `synthesizer`: profile, tess, backend, hand,
    joint_order; the back end defaults to "tbb", which works in any worker whatever the start
    method) with Synthesizer.render's camera options in `render` (cameras, height, width,
    views, camera_setup, fit, min_pixels, camera_seed; sensor, sensor_seed, background, arm,
    object, grasp, hands as Synthesizer.render takes them; with grasp an item's dofs are the
    closed pose, with hands=2 its keypoints are 42). Pose k is sample k of `seed`, the pose
    of global index k (its sampled cameras and side depend on k), and camera_seed defaults to
    `seed` as in generate, so with the same options an item equals what
    ``generate --sample MODE --seed SEED`` writes for pose k.

    Workers: the poses of an epoch are cut into blocks of `block` consecutive samples (default
    16; in mode "sequence" one sequence, `frames` samples, and any block a whole number of
    sequences); worker w of W takes blocks w, w + W, w + 2W, ...: disjoint, and reproducible
    from (seed, worker, index).

    Epochs do not advance on their own: every pass over the dataset gives epoch `epoch`'s
    samples (the same stream, as a DistributedSampler's without set_epoch). Call
    set_epoch(e) before each epoch for new samples: epoch e holds samples
    e * poses_per_epoch onward. The epoch lives in shared memory, so set_epoch in the main
    process reaches workers that already run (persistent_workers=True) as well as new ones.

    The Synthesizer is made inside each process on first use (nothing is opened before the
    fork); each worker runs `threads_per_worker` oneTBB threads (default 1; 0 = all cores).
    Bad options raise ValueError / handsynth.Error here, not in a worker mid-epoch.
    background_depth: the depth of pixels without the hand; transform: a callable applied to
    each item.
    """

    def __init__(self, length, seed=_SAMPLE["seed"], mode=_SAMPLE["mode"], sampler=None,
                 synthesizer=None,
                 render=None, block=None, threads_per_worker=1, background_depth=0.0,
                 transform=None):
        if isinstance(length, bool) or not isinstance(length, (int, np.integer)) or length < 1:
            raise ValueError(f"length: expected an integer >= 1, got {length!r}")
        if mode not in _MODES:
            raise ValueError(f"mode: unknown sampling mode {mode!r} ({', '.join(_MODES)})")
        if transform is not None and not callable(transform):
            raise TypeError(f"transform: expected a callable, got {type(transform).__name__}")
        self.seed = int(seed)
        self.mode = mode
        self.sampler = dict(sampler or {})
        self.synthesizer = dict(synthesizer or {})
        self.synthesizer.setdefault("backend", "tbb")
        self.render = dict(render or {})
        unknown = sorted(set(self.render) - _RENDER_KEYS)
        if unknown:
            raise ValueError(f"render: unknown option(s) {unknown} ({sorted(_RENDER_KEYS)})")
        # The size as render takes it (height=, width=), checked now: a non-square size= is
        # refused rather than read in either order.
        height, width = _size(self.render.pop("size", None), self.render.pop("height", None),
                              self.render.pop("width", None))
        self.render.update(height=height, width=width)
        views = self.render.get("views", 0)
        if isinstance(views, bool) or not isinstance(views, (int, np.integer)) or \
                not 0 <= views <= 256:
            raise ValueError(f"render: views= must be 0 (fixed cameras) or 1..256, got {views!r}")
        if views > 0:
            self.render.setdefault("camera_seed", self.seed)  # as generate's --camera-seed
        self.frames = self.sampler.get("frames", _SAMPLE["frames"]) if mode == "sequence" else 1
        if isinstance(self.frames, bool) or not isinstance(self.frames, (int, np.integer)) or \
                self.frames < 1:
            raise ValueError(f"sampler: frames= must be an integer >= 1, got {self.frames!r}")
        self.frames = int(self.frames)
        if block is None:
            block = self.frames if mode == "sequence" else 16
        if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
            raise ValueError(f"block: expected an integer >= 1, got {block!r}")
        if block % self.frames != 0:
            raise ValueError(f"block: {block} samples is not a whole number of sequences of "
                             f"frames={self.frames} (give a multiple of {self.frames})")
        self.block = int(block)
        self.threads_per_worker = threads_per_worker
        self.background_depth = float(background_depth)
        self.transform = transform
        # Checked now (a bad option fails here, not in a worker): the sampler's options by
        # one sequence's draw, the cameras by their count, the size by its parsing.
        sample(self.frames, mode=self.mode, seed=self.seed, **self.sampler)
        self.views_per_pose = views if views > 0 else camera_count(
            self.render.get("cameras") or _RENDER["cameras"])
        poses = -(-int(length) // self.views_per_pose)
        # Whole sequences per epoch, so every epoch and block starts on a sequence.
        self.poses_per_epoch = -(-poses // self.frames) * self.frames
        self.length = int(length)
        self._epoch = torch.zeros((), dtype=torch.int64).share_memory_()
        self._synth = None
        self._synth_pid = None

    @property
    def epoch(self):
        """The epoch whose samples the next pass gives (set_epoch sets it)."""
        return int(self._epoch)

    def set_epoch(self, epoch):
        """Epoch `epoch`'s samples from the next pass on (in every worker, persistent ones
        included)."""
        if isinstance(epoch, bool) or not isinstance(epoch, (int, np.integer)) or epoch < 0:
            raise ValueError(f"epoch: expected an integer >= 0, got {epoch!r}")
        if (int(epoch) + 1) * self.poses_per_epoch > 2**63:
            raise ValueError(f"epoch: {epoch} runs past the last sample index")
        self._epoch.fill_(int(epoch))

    def __len__(self):
        return self.length

    def _synthesizer(self):
        # One per process: a Synthesizer inherited through fork (the parent iterated first)
        # would carry the parent's OpenCL and thread state into the worker.
        if self._synth is None or self._synth_pid != os.getpid():
            self._synth = Synthesizer(**self.synthesizer)
            self._synth_pid = os.getpid()
        return self._synth

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_synth"] = state["_synth_pid"] = None  # made again where it is used
        return state

    def blocks(self, worker=0, workers=1, epoch=None):
        """The (first, count) sample ranges worker `worker` of `workers` renders in `epoch`
        (default: the current one)."""
        epoch = self.epoch if epoch is None else epoch
        start = epoch * self.poses_per_epoch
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
        epoch = self.epoch  # read once: the whole pass is one epoch
        start = epoch * self.poses_per_epoch
        for first, count in self.blocks(worker, workers, epoch):
            drawn = sample(count, mode=self.mode, seed=self.seed, first=first, **self.sampler)
            out = synth.render(drawn["poses"], shapes=drawn["shapes"], first_index=first,
                               side_seed=self.seed, **self.render)
            shapes = drawn["shapes"]
            for i in range(count):
                for v in range(out["depth"].shape[1]):
                    if (first + i - start) * self.views_per_pose + v >= self.length:
                        return
                    item = _item(out["depth"][i, v], out["normals"][i, v], out["part"][i, v],
                                 out["keypoints_2d"][i, v], out["keypoints_camera"][i, v],
                                 out["keypoints_3d"][i], out["visible"][i, v],
                                 out["intrinsics"][i, v], out["extrinsics"][i, v],
                                 out["bbox"][i, v], first + i, v, self.background_depth,
                                 bool(out["left"][i]),
                                 out["poses"][i] if "poses" in out else drawn["poses"][i],
                                 np.ones(len(shape_factors())) if shapes is None else shapes[i],
                                 out["depth_sensor"][i, v] if "depth_sensor" in out else None,
                                 out["part_amodal"][i, v] if "part_amodal" in out else None)
                    yield item if self.transform is None else self.transform(item)
