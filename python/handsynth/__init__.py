"""handsynth: synthetic hand poses in Python.

The C++ core of the ``handsynth`` program, one import away: meshes, depth, normal and part
maps and keypoints of hand poses, computed in memory by the same pipeline, evaluators and
annotations as ``handsynth generate`` (the arrays hold the numbers the files hold, bit for
bit), plus readers for what ``generate`` writes and PyTorch datasets (``handsynth.torch``).

Conventions (README "Outputs"): millimetres; angles in degrees; hand space has the wrist at
the origin, fingers toward -z, the back of the hand toward +y; cameras follow OpenCV (x right,
y down, z forward); depth is z along the optical axis, +inf where there is no hand.

Quick start::

    import handsynth
    synth = handsynth.Synthesizer()                      # default profile, T = 8
    poses = handsynth.sample(16, mode="prior", seed=1)["poses"]
    out = synth.render(poses, cameras="back", size=(256, 256))
    out["depth"].shape                                   # (16, 1, 256, 256) float32, mm
"""

import os as _os

import numpy as _np

from . import _handsynth
from ._handsynth import Error, Synthesizer, read_exr, set_num_threads
from .readers import (
    read_batch,
    read_depth_exr,
    read_depth_png16,
    read_manifest,
    read_maps,
    read_run_record,
)

__version__ = _handsynth.__version__
NUM_DOFS = _handsynth.NUM_DOFS
NUM_SHAPE_FACTORS = _handsynth.NUM_SHAPE_FACTORS
NUM_KEYPOINTS = _handsynth.NUM_KEYPOINTS
OPENCL_BUILT_IN = _handsynth.OPENCL_BUILT_IN

__all__ = [
    "Error",
    "Synthesizer",
    "sample",
    "dofs",
    "dof_units",
    "shape_factors",
    "profiles",
    "profile",
    "rest_pose",
    "keypoint_names",
    "joint_orders",
    "joint_order",
    "convert_keypoints",
    "part_names",
    "data_dir",
    "set_num_threads",
    "read_exr",
    "read_maps",
    "read_depth_exr",
    "read_depth_png16",
    "read_manifest",
    "read_batch",
    "read_run_record",
]


def sample(count, mode="prior", seed=0, first=0, **options):
    """Draws poses with the sampler of ``handsynth sample`` / ``generate --sample``.

    Sample k depends only on (seed, k): ``sample(10, first=5)`` equals rows 5..14 of
    ``sample(15)``, and ``generate --sample MODE --seed S`` renders the same poses.
    mode: "uniform", "prior", "gestures" or "sequence". Options (the CLI's flags):
    profile, shapes ("mean" or "sample"), rotation_deg, translation_mm, max_penetration_mm
    (<= 0: no check), max_attempts, gestures (a gesture CSV), weights ({name: weight}),
    noise_deg, frames, fps, dip_pip_ratio, dip_noise_deg, mcp_correlation.

    Returns a dict: poses (count, 26) float32 (file units, canonical order, see dofs()),
    shapes (count, 12) float32 or None (mean shape), ids (list of str), time_s (count,) or
    None (sequences only), attempts (count,) int32, penetration_mm (count,), unresolved
    (count,) bool, first, seed.
    """
    return _handsynth.sample(count, mode=mode, seed=seed, first=first, **options)


def dofs():
    """The 26 pose values in canonical order (the columns of a pose array)."""
    return [name for name, _ in _handsynth.dofs()]


def dof_units():
    """{dof name: "deg" or "mm"}."""
    return dict(_handsynth.dofs())


def shape_factors():
    """The 12 hand-shape factors in canonical order (columns of a shapes array)."""
    return _handsynth.shape_factors()


def data_dir():
    """(directory, origin) of the bundled data: origin is "environment" ($HANDSYNTH_DATA_DIR),
    "installed" (beside the installed module), "source tree" (a build tree) or "missing"."""
    return tuple(_handsynth.data_dir())


def profiles():
    """Names of the bundled hand profiles (any profile .json path works too)."""
    directory = _os.path.join(data_dir()[0], "profiles")
    return sorted(f[:-5] for f in _os.listdir(directory) if f.endswith(".json"))


def profile(name="default"):
    """A profile's name, origin file, rest pose and joint limits (lower, upper; (26,) arrays
    in file units)."""
    return _handsynth.profile_info(name)


def rest_pose(name="default", count=None):
    """The profile's rest pose, (26,) float32, or (count, 26) repeated."""
    rest = _np.asarray(profile(name)["rest"], dtype=_np.float32)
    return rest if count is None else _np.tile(rest, (count, 1))


def keypoint_names():
    """The 21 keypoints in MediaPipe order (the order of every keypoint array by default)."""
    return _handsynth.keypoint_names()


def joint_orders():
    """Names of the keypoint orders: mediapipe21, ho3d21, interhand21, rhd21."""
    return _handsynth.joint_orders()


def joint_order(name):
    """Output index k of order `name` holds MediaPipe keypoint joint_order(name)[k]."""
    return _np.asarray(_handsynth.joint_order(name), dtype=_np.int64)


def convert_keypoints(keypoints, source, target):
    """Reorders keypoints (..., 21, C) from order `source` to order `target`."""
    src = joint_order(source)
    inverse = _np.empty_like(src)
    inverse[src] = _np.arange(len(src))
    return _np.asarray(keypoints)[..., inverse[joint_order(target)], :]


def part_names():
    """Part-id table of the part maps and mesh part ids (0 is the background)."""
    return _handsynth.part_names()
