"""handsynth: synthetic hand poses in Python.

The C++ core of the ``handsynth`` program, one import away: meshes, depth, normal and part
maps and keypoints of hand poses, computed in memory by the same pipeline, evaluators and
annotations as ``handsynth generate`` (the arrays hold the numbers the files hold, bit for
bit), plus readers for what ``generate`` writes and PyTorch datasets (``handsynth.torch``).

Conventions (docs/conventions.md "Outputs"): millimetres; angles in degrees; hand space has the wrist at
the origin, fingers toward -z, the back of the hand toward +y; cameras follow OpenCV (x right,
y down, z forward); depth is z along the optical axis, +inf where there is no hand.

Quick start::

    import handsynth
    synth = handsynth.Synthesizer()                      # default profile and T
    poses = handsynth.sample(16, mode="prior", seed=1)["poses"]
    out = synth.render(poses, cameras="back", height=240, width=320)
    out["depth"].shape                                   # (16, 1, 240, 320) float32, mm

Sizes are torch's order: (height, width), or explicit height= and width= (the command line's
--size is WxH; a non-square size= is refused rather than read either way).

Fork: a process forked after this one used OpenCL (a DataLoader worker) cannot use OpenCL
(PoCL's runtime does not survive fork): there backend "auto" runs on oneTBB with a
RuntimeWarning, and backend "opencl" raises handsynth.Error naming the fix (backend "tbb" in
workers, or the spawn / forkserver start method). Nothing waits forever.
"""

import numbers as _numbers
import os as _os
import warnings as _warnings

import numpy as _np

from . import _handsynth
from ._handsynth import Error, opencl_inherited_through_fork, read_exr, set_num_threads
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
    "body_names",
    "draw_keypoints",
    "data_dir",
    "set_num_threads",
    "opencl_inherited_through_fork",
    "read_exr",
    "read_maps",
    "read_depth_exr",
    "read_depth_png16",
    "read_manifest",
    "read_batch",
    "read_run_record",
]


_MAX_INDEX = 2**64 - 1

# The defaults of the bound callables, from the C++ option structs (hs::SynthesizerOptions,
# hs::ViewOptions, hs::SamplerOptions, ...): the wrappers below take theirs from here.
_DEFAULTS = _handsynth.defaults()
_SYNTH = _DEFAULTS["Synthesizer"]
_MESHES = _DEFAULTS["Synthesizer.meshes"]
_RENDER = _DEFAULTS["Synthesizer.render"]
_SAMPLE = _DEFAULTS["sample"]


def _integer(name, value, lo=0, hi=_MAX_INDEX):
    """`value` as an int in [lo, hi], else a TypeError / ValueError naming `name` (and only
    its own value, never the other arguments)."""
    if isinstance(value, bool) or not isinstance(value, (_numbers.Integral, _np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    value = int(value)
    if not lo <= value <= hi:
        raise ValueError(f"{name}: {value} outside {lo}..{'2**64 - 1' if hi == _MAX_INDEX else hi}")
    return value


def _number(name, value):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (_numbers.Real, _np.number)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    return float(value)


def _text(name, value, optional=False):
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected a str, got {type(value).__name__}")
    return value


def _poses_array(poses):
    """The poses as a float32 array, with a TypeError that names the type, not the data."""
    try:
        return _np.asarray(poses, dtype=_np.float32)
    except (TypeError, ValueError) as e:
        raise TypeError(f"poses: not convertible to a float32 array ({type(poses).__name__}: "
                        f"{str(e).splitlines()[0][:120]})") from None


def _warn_if_radians(poses):
    """A batch whose every angle lies within +-pi holds radians, most likely: the angles are
    degrees (a finger flexed by 1 rad would be 57.3). The rest pose alone (every angle 0)
    does not warn."""
    if poses.ndim not in (1, 2) or poses.shape[-1] < NUM_DOFS or poses.size == 0:
        return
    angles = poses.reshape(-1, poses.shape[-1])[:, _ANGLE_COLUMNS]
    if not _np.isfinite(angles).all():
        return  # the library names the bad value
    largest = float(_np.abs(angles).max())
    if 0 < largest <= _np.pi:
        _warnings.warn(f"poses: every angle of this batch is within +-pi (largest {largest:.3g}):"
                       " angles are degrees; were radians passed? (np.degrees converts)",
                       RuntimeWarning, stacklevel=3)


def _size(size, height, width):
    """(height, width) from size= (an int, or (H, W) with H == W) or height= / width=."""
    if size is not None:
        if height is not None or width is not None:
            raise ValueError("size=: give either size= or height= and width=, not both")
        if isinstance(size, (_numbers.Integral, _np.integer)) and not isinstance(size, bool):
            height = width = size
        else:
            try:
                pair = tuple(size)
            except TypeError:
                raise TypeError(f"size: expected an int or (height, width), got "
                                f"{type(size).__name__}") from None
            if len(pair) != 2:
                raise ValueError(f"size: expected (height, width), got {len(pair)} values")
            if pair[0] != pair[1]:
                raise ValueError(f"size={tuple(pair)}: a non-square size is ambiguous (torch's "
                                 "(height, width) or the command line's WxH?): give height= and "
                                 "width=")
            height, width = pair
    height = _RENDER["height"] if height is None else height
    width = _RENDER["width"] if width is None else width
    return _integer("height", height, 1, 8192), _integer("width", width, 1, 8192)


class Synthesizer(_handsynth.Synthesizer):
    """Meshes and rendered views of poses, computed by generate's own pipeline.

    Synthesizer(profile, tess, backend, hand, joint_order, clamp, cl_device), each with the
    library's default (hs::SynthesizerOptions; see the signature). profile: a bundled name or
    a .json path; tess: the tessellation T; backend: "auto" (OpenCL if usable, else oneTBB;
    .notice says which), "opencl", "tbb", "serial"; hand: "right", "left" or "both" (per pose);
    joint_order: the keypoints' order (joint_orders()); clamp: clamp out-of-limit values
    rather than raise; cl_device: the OpenCL device (-1: the first usable). Attributes:
    backend, notice, tess, profile, vertex_count; topology() -> faces (F, 3) int64,
    faces_left, part_ids.
    """

    def __init__(self, profile=_SYNTH["profile"], tess=_SYNTH["tess"], backend=_SYNTH["backend"],
                 hand=_SYNTH["hand"], joint_order=_SYNTH["joint_order"], clamp=_SYNTH["clamp"],
                 cl_device=_SYNTH["cl_device"]):
        super().__init__(_text("profile", profile), _integer("tess", tess, -2**31, 2**31 - 1),
                         _text("backend", backend), _text("hand", hand),
                         _text("joint_order", joint_order), bool(clamp),
                         _integer("cl_device", cl_device, -1, 1023))

    def meshes(self, poses, shapes=_MESHES["shapes"], ids=_MESHES["ids"],
               first_index=_MESHES["first_index"], side_seed=_MESHES["side_seed"],
               penetration=_MESHES["penetration"]):
        """Posed meshes: vertices and normals (N, V, 3) float32 mm, left (N,) bool,
        keypoints_3d (N, 21, 3), plus topology().

        poses: (N, 26) or (26,) DOFs in file units (degrees, mm), or (N, 38) with the shape
        factors after them; shapes: (N, 12) shape factors (None: the mean shape); ids: N pose
        ids; pose i has global index first_index + i (hand="both" takes its side from
        side_seed and that index). penetration=True also measures how deep one part of the
        hand reaches into another: penetration_mm (N,) float64 (the manifest's, unrounded) and
        penetration_bodies (N, 2) int8 (the bodies of the inner and outer part: indices into
        body_names(), the same twice for a fold within one body; -1 when none)."""
        poses = _poses_array(poses)
        _warn_if_radians(poses)
        return super().meshes(poses, shapes, ids, _integer("first_index", first_index),
                              _integer("side_seed", side_seed), bool(penetration))

    def render(self, poses, cameras=None, size=None, shapes=_RENDER["shapes"], ids=_RENDER["ids"],
               views=_RENDER["views"], camera_setup=None, fit=None, min_pixels=None,
               camera_seed=None, first_index=_RENDER["first_index"],
               side_seed=_RENDER["side_seed"], meshes=_RENDER["meshes"], *, height=None,
               width=None, penetration=_RENDER["penetration"], sensor=None,
               sensor_seed=_RENDER["sensor_seed"], background=_RENDER["background"],
               arm=_RENDER["arm"], object=_RENDER["object"], grasp=_RENDER["grasp"],
               hands=_RENDER["hands"]):
        """Rendered views: depth (N, K, H, W) float32 mm (+inf background), normals
        (N, K, H, W, 3), part (N, K, H, W) uint8, keypoints_2d (N, K, 21, 2), keypoints_camera
        (N, K, 21, 3), keypoints_3d (N, 21, 3), visible (N, K, 21), intrinsics (N, K, 3, 3),
        extrinsics (N, K, 4, 4), bbox (N, K, 4), left (N,), camera_names; with meshes=True
        also vertices and mesh_normals; with penetration=True penetration_mm and
        penetration_bodies as in meshes(); with sensor= (a model name: "kinect-v1",
        "kinect-azure", "realsense-d435", "nguyen", or a sensor file; None or "ideal": none)
        depth_sensor (N, K, H, W) float32 mm (0 where the sensor measures nothing) and valid
        (N, K, H, W) bool, as ``generate --sensor NAME --sensor-seed sensor_seed`` writes;
        background= "plane", "wall" or "table" draws a surface behind or under the hand in
        every view (its part id one past part_names(); placed from sensor_seed), as
        ``generate --background``; arm= "long" (the forearm continued out of the frame),
        "stub" (the profile's forearm and its end dome) or "auto" (long with views=), as
        ``generate --arm``; object= "sphere", "cylinder", "box", "capsule" or "mixed" puts an
        object into every pose's scene (placed from sensor_seed), as ``generate --object``,
        and adds part_amodal (N, K, H, W) uint8 (the hand alone), object_kind and
        object_placement (N names), object_size (N, 3; unused sizes 0), object_centre (N, 3)
        and object_rotation (N, 3, 3) in the hand's own frame, and object_clearance (N,);
        grasp=True (with object=) closes the fingers onto it, as ``generate --grasp``, and adds
        poses (N, 26) float32 (the closed poses: what was rendered), contacts (N, 5, 3) mm,
        contact_gaps (N, 5) mm and touching (N, 5) bool, per chain thumb .. little; hands=2
        puts a second hand, a left one, beside every pose's (placed from sensor_seed), as
        ``generate --hands 2``: the keypoint arrays hold 42 (the right hand's 21, then the
        left's), with bbox_left (N, K, 4), second_poses (N, 26) (of its right-hand mirror image)
        and second_arrangement (N names).

        poses, shapes, ids, first_index, side_seed: as in meshes(). Cameras: `cameras` (a
        preset, "all", a comma list or a camera file; None: the library's default), or views=K
        sampled cameras per pose, which alone take camera_setup ("sphere", "egocentric",
        "desk", "third-person"), fit, min_pixels and camera_seed (None: the library's
        defaults; handsynth._handsynth.defaults() lists them). Size: height= and width= (None:
        the library's default), or size=n / size=(n, n)."""
        h, w = _size(size, height, width)
        poses = _poses_array(poses)
        _warn_if_radians(poses)
        return super().render(
            poses, _text("cameras", cameras, optional=True), h, w, shapes, ids,
            _integer("views", views, 0, 256), _text("camera_setup", camera_setup, optional=True),
            _number("fit", fit), _number("min_pixels", min_pixels),
            None if camera_seed is None else _integer("camera_seed", camera_seed),
            _integer("first_index", first_index), _integer("side_seed", side_seed),
            bool(meshes), bool(penetration), _text("sensor", sensor, optional=True),
            _integer("sensor_seed", sensor_seed), _text("background", background),
            _text("arm", arm), _text("object", object), bool(grasp),
            _integer("hands", hands, 1, 2))


def sample(count, mode=_SAMPLE["mode"], seed=_SAMPLE["seed"], first=_SAMPLE["first"], **options):
    """Draws poses with the sampler of ``handsynth sample`` / ``generate --sample``.

    Sample k depends only on (seed, k): ``sample(10, first=5)`` equals rows 5..14 of
    ``sample(15)``, and ``generate --sample MODE --seed S`` renders the same poses.
    mode: "uniform", "prior", "gestures" or "sequence". Options (the CLI's flags):
    profile, shapes ("mean" or "sample"), rotation_deg, translation_mm, max_penetration_mm
    (<= 0: no check), max_attempts, gestures (a gesture CSV), weights ({name: weight}),
    noise_deg, frames, fps, dip_pip_ratio, dip_noise_deg, mcp_correlation; their defaults
    are the sampler's (handsynth._handsynth.defaults()["sample"]).

    Returns a dict: poses (count, 26) float32 (file units, canonical order, see dofs()),
    shapes (count, 12) float32 or None (mean shape), ids (list of str), time_s (count,) or
    None (sequences only), attempts (count,) int32, penetration_mm (count,), unresolved
    (count,) bool, first, seed. count, first and seed are integers >= 0 with
    first + count <= 2**64 - 1 (else ValueError).
    """
    count, first = _integer("count", count), _integer("first", first)
    if first + count > _MAX_INDEX:
        raise ValueError(f"first: {first} + count {count} runs past the last sample index "
                         "(first + count must be at most 2**64 - 1)")
    return _handsynth.sample(count, mode=_text("mode", mode), seed=_integer("seed", seed),
                             first=first, **options)


def _angle_columns():
    return [i for i, (_, unit) in enumerate(_handsynth.dofs()) if unit == "deg"]


_ANGLE_COLUMNS = _angle_columns()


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


def profile(name=_DEFAULTS["profile_info"]["name"]):
    """A profile's name, origin file, rest pose and joint limits (lower, upper; (26,) arrays
    in file units) and its coupled limits (coupled: a list of dicts dof, by, upper, where
    upper lists (by value, dof's upper limit) points, linear between, constant beyond)."""
    return _handsynth.profile_info(name)


def rest_pose(name=_DEFAULTS["profile_info"]["name"], count=None):
    """The rest pose of profile `name`, (26,) float32, or (count, 26) repeated."""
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


def body_names():
    """The hand's bodies by id (the fingers from the thumb, then the palm), as penetration
    measures name them (the manifest's penetration_bodies, Synthesizer's penetration=True)."""
    return _handsynth.body_names()


# The hand's bones in MediaPipe order: thumb, index, middle, ring, little, and the palm.
SKELETON = [(0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (0, 9), (9, 10),
            (10, 11), (11, 12), (0, 13), (13, 14), (14, 15), (15, 16), (0, 17), (17, 18),
            (18, 19), (19, 20), (5, 9), (9, 13), (13, 17)]
_FINGER_COLORS = [(255, 64, 64), (255, 200, 0), (64, 220, 64), (0, 170, 255), (200, 80, 255)]


def _bone_color(a, b):
    if b <= 4:
        return _FINGER_COLORS[0]
    if a in (5, 9, 13) and b in (9, 13, 17):
        return (255, 255, 255)  # palm
    return _FINGER_COLORS[(max(a, b) - 1) // 4]


# The keypoints' order by default: the one a Synthesizer writes by default.
def draw_keypoints(image, keypoints_2d, visible=None, joint_order=_SYNTH["joint_order"], radius=2):
    """An RGB picture (H, W, 3) uint8 of `image` with the hand's skeleton drawn over it.

    image: (H, W) (a depth map: scaled to grey, +inf / 0 background black), (1, H, W) or
    (3, H, W) (a dataset item's depth or normals tensor), or (H, W, 3); numpy or torch.
    keypoints_2d: (21, 2) pixels (x right, y down) in `joint_order`; NaN points (behind the
    camera) are skipped, and so are the invisible ones when `visible` (21,) is given (drawn
    as hollow points otherwise). radius: the points' radius in pixels. No dependency beyond
    numpy."""
    picture = _rgb(_np.asarray(image.detach().cpu() if hasattr(image, "detach") else image))
    kp = _np.asarray(keypoints_2d.detach().cpu() if hasattr(keypoints_2d, "detach")
                     else keypoints_2d, dtype=_np.float64)
    if kp.shape != (NUM_KEYPOINTS, 2):
        raise ValueError(f"keypoints_2d: expected shape ({NUM_KEYPOINTS}, 2), got {kp.shape}")
    kp = convert_keypoints(kp, joint_order, "mediapipe21")
    shown = _np.isfinite(kp).all(axis=1)
    if visible is not None:
        vis = _np.asarray(visible.detach().cpu() if hasattr(visible, "detach") else visible,
                          dtype=bool).reshape(-1)
        shown &= convert_keypoints(vis[:, None], joint_order, "mediapipe21")[:, 0]
    height, width = picture.shape[:2]
    for a, b in SKELETON:
        if shown[a] and shown[b]:
            length = float(_np.hypot(*(kp[b] - kp[a])))
            t = _np.linspace(0.0, 1.0, max(2, int(length * 2) + 1))[:, None]
            points = _np.rint(kp[a] + t * (kp[b] - kp[a])).astype(_np.int64)
            inside = ((points >= 0) & (points < [width, height])).all(axis=1)
            picture[points[inside, 1], points[inside, 0]] = _bone_color(a, b)
    ys, xs = _np.mgrid[-radius:radius + 1, -radius:radius + 1]
    disc = xs**2 + ys**2 <= radius * radius
    for j in _np.flatnonzero(shown):
        cx, cy = _np.rint(kp[j]).astype(_np.int64)
        px, py = cx + xs[disc], cy + ys[disc]
        inside = (px >= 0) & (px < width) & (py >= 0) & (py < height)
        picture[py[inside], px[inside]] = (255, 255, 255) if j == 0 else _bone_color(0, max(j, 1))
    return picture


def _rgb(image):
    if image.ndim == 3 and image.shape[0] in (1, 3) and image.shape[-1] not in (1, 3):
        image = _np.moveaxis(image, 0, -1)
    if image.ndim == 3 and image.shape[-1] == 1:
        image = image[..., 0]
    if image.ndim == 2:
        depth = image.astype(_np.float64)
        hand = _np.isfinite(depth) & (depth != 0)
        grey = _np.zeros(depth.shape)
        if hand.any():
            near, far = depth[hand].min(), depth[hand].max()
            grey[hand] = 1.0 - 0.75 * (depth[hand] - near) / max(far - near, 1e-9)
        return _np.repeat((grey * 255).astype(_np.uint8)[..., None], 3, axis=-1)
    if image.ndim == 3 and image.shape[-1] == 3:
        if image.dtype == _np.uint8:
            return image.copy()
        values = _np.nan_to_num(image.astype(_np.float64))
        if values.min() < 0:  # normals in [-1, 1]
            values = (values + 1) / 2
        return (_np.clip(values, 0, 1) * 255).astype(_np.uint8)
    raise ValueError(f"image: expected (H, W), (1, H, W), (3, H, W) or (H, W, 3), got "
                     f"{image.shape}")
