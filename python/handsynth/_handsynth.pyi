"""Type stub of handsynth._handsynth, the C++ core (pybind11). The handsynth package wraps it;
tests/python/test_bindings.py checks this file against the built module: every public name,
and each function's argument names and defaults."""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str
NUM_DOFS: int
NUM_SHAPE_FACTORS: int
NUM_KEYPOINTS: int
OPENCL_BUILT_IN: bool

class Error(ValueError):
    """Bad input (a malformed file, an out-of-range value, an unknown name) or a failed read."""

def python_wording(message: str) -> str: ...
def opencl_inherited_through_fork() -> bool: ...
def set_num_threads(n: int) -> None: ...
def data_dir() -> Tuple[str, str]: ...
def dofs() -> List[Tuple[str, str]]: ...
def shape_factors() -> List[str]: ...
def keypoint_names() -> List[str]: ...
def joint_orders() -> List[str]: ...
def joint_order(name: str) -> List[int]: ...
def part_names() -> List[str]: ...
def profile_info(name: str = "default") -> Dict[str, Any]: ...
def read_exr(path: str) -> Dict[str, Any]: ...
def read_png16(path: str) -> npt.NDArray[np.uint16]: ...
def sample(
    count: int,
    mode: str = "prior",
    seed: int = 0,
    first: int = 0,
    profile: str = "default",
    shapes: str = "mean",
    rotation_deg: float = 30.0,
    translation_mm: float = 0.0,
    max_penetration_mm: float = 1.0,
    max_attempts: int = 32,
    gestures: str = "",
    weights: Optional[Mapping[str, float]] = None,
    noise_deg: float = 5.0,
    frames: int = 30,
    fps: float = 30.0,
    dip_pip_ratio: float = 0.6666666666666666,
    dip_noise_deg: float = 5.0,
    mcp_correlation: float = 0.6,
) -> Dict[str, Any]: ...
def body_names() -> List[str]: ...
def camera_count(cameras: str) -> int: ...
def defaults() -> Dict[str, Dict[str, Any]]: ...

class Synthesizer:
    def __init__(
        self,
        profile: str = "default",
        tess: int = 8,
        backend: str = "auto",
        hand: str = "right",
        joint_order: str = "mediapipe21",
        clamp: bool = False,
        cl_device: int = -1,
    ) -> None: ...
    @property
    def backend(self) -> str: ...
    @property
    def notice(self) -> str: ...
    @property
    def tess(self) -> int: ...
    @property
    def profile(self) -> str: ...
    @property
    def vertex_count(self) -> int: ...
    def topology(self) -> Dict[str, npt.NDArray[Any]]: ...
    def meshes(
        self,
        poses: npt.ArrayLike,
        shapes: Optional[npt.ArrayLike] = None,
        ids: Optional[Sequence[str]] = None,
        first_index: int = 0,
        side_seed: int = 0,
        penetration: bool = False,
    ) -> Dict[str, Any]: ...
    def render(
        self,
        poses: npt.ArrayLike,
        cameras: Optional[str] = None,
        height: int = 256,
        width: int = 256,
        shapes: Optional[npt.ArrayLike] = None,
        ids: Optional[Sequence[str]] = None,
        views: int = 0,
        camera_setup: Optional[str] = None,
        fit: Optional[float] = None,
        min_pixels: Optional[float] = None,
        camera_seed: Optional[int] = None,
        first_index: int = 0,
        side_seed: int = 0,
        meshes: bool = False,
        penetration: bool = False,
        sensor: Optional[str] = None,
        sensor_seed: int = 0,
        background: str = "none",
        arm: str = "auto",
        object: str = "none",
        grasp: bool = False,
        hands: int = 1,
    ) -> Dict[str, Any]: ...
