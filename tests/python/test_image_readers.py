"""The map files in the image readers people use: OpenCV (python3-opencv) reads the depth-only
EXR (maps="depth-exr": channel Y) as the depth, equal to the Z channel handsynth's reader gives,
and the 16-bit PNG as its uint16 millimetres; on the default map file (channels Z, N.X N.Y N.Z,
part) it returns zeros, as the README says."""

import os

import numpy as np
import pytest

os.environ["OPENCV_IO_ENABLE_OPENEXR"] = "1"  # before cv2 reads its first EXR
if os.environ.get("HANDSYNTH_REQUIRE_PYTHON") == "1":
    import cv2  # noqa: E402  (CI installs python3-opencv: a missing one is a failure)
else:
    cv2 = pytest.importorskip("cv2")

import handsynth  # noqa: E402


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("readers") / "run"
    run_cli("generate", "--sample", "prior", "--count", "4", "--seed", "5", "--views", "2",
            "--size", "64x48", "--tess", "4", "--mesh", "none", "--maps", "exr,depth-exr,png16",
            "--backend", "tbb", "--quiet", "--out", out)
    return out


def test_opencv_reads_the_depth_only_exr_as_the_depth(run):
    records = handsynth.read_manifest(run)
    assert len(records) == 4
    for record in records:
        assert len(record["views"]) == 2
        for view in record["views"]:
            name = os.path.basename(view["file"])[:-len(".exr")]
            assert view["depth_exr"] == f"maps/{name}_depth.exr"
            z = handsynth.read_maps(os.path.join(run, view["file"]))["depth"]
            depth = cv2.imread(os.path.join(run, view["depth_exr"]), cv2.IMREAD_UNCHANGED)
            assert depth is not None
            assert depth.dtype == np.float32 and depth.shape == (48, 64)
            assert np.isinf(z).any() and np.isfinite(z).any()
            np.testing.assert_array_equal(depth, z)  # +inf background included
            np.testing.assert_array_equal(
                handsynth.read_depth_exr(os.path.join(run, view["depth_exr"])), z)
            # The 16-bit PNG: uint16 millimetres as stored (0 background).
            units = cv2.imread(os.path.join(run, view["depth_png16"]), cv2.IMREAD_UNCHANGED)
            assert units.dtype == np.uint16 and units.shape == (48, 64)
            png = handsynth.read_depth_png16(os.path.join(run, view["depth_png16"]))
            np.testing.assert_array_equal(np.where(units == 0, np.inf, units.astype(np.float32)),
                                          png)
    conventions = handsynth.read_run_record(run)["conventions"]
    assert "Y" in conventions["depth_exr"]


def test_opencv_does_not_read_the_default_map_file(run):
    # OpenCV's EXR decoder takes only R, G, B (A) or Y: the default file's Z is not read.
    view = handsynth.read_manifest(run)[0]["views"][0]
    image = cv2.imread(os.path.join(run, view["file"]), cv2.IMREAD_UNCHANGED)
    z = handsynth.read_maps(os.path.join(run, view["file"]))["depth"]
    assert image is None or not np.any(image), "OpenCV now reads the default map file"
    assert np.isfinite(z).any()
