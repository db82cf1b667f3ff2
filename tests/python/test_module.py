"""The module's arrays against the files `handsynth generate` writes for the same poses and
cameras: bytes or exact values (the module and the program share the pipeline, evaluators and
annotations, so every number must be equal, not close)."""

import math
import os

import numpy as np
import pytest

import handsynth


def _views_equal(out, records, out_dir, float_normals=False):
    """Every view of every pose: maps equal to the EXR files, annotations to the manifest."""
    assert len(records) == out["depth"].shape[0]
    for i, record in enumerate(records):
        assert record["index"] == i + records[0]["index"]
        np.testing.assert_array_equal(
            out["keypoints_3d"][i], np.asarray(record["keypoints_hand"], dtype=np.float32))
        assert bool(out["left"][i]) == (record.get("side", "right") == "left")
        for v, view in enumerate(record["views"]):
            maps = handsynth.read_maps(os.path.join(out_dir, view["file"]))
            # Depth: FLOAT in the file, the same bits (background +inf included).
            assert maps["depth"].dtype == np.float32
            assert out["depth"][i, v].tobytes() == maps["depth"].tobytes()
            # Normals: HALF in the file by default: the module's float32 rounded to half.
            normals = out["normals"][i, v]
            stored = normals if float_normals else normals.astype(np.float16)
            assert stored.tobytes() == maps["normals"].astype(stored.dtype).tobytes()
            assert maps["normals"].dtype == (np.float32 if float_normals else np.float16)
            np.testing.assert_array_equal(out["part"][i, v], maps["part"])
            cam = view["camera"]
            assert out["camera_names"][i][v] == cam["name"] == maps["view"]
            k = out["intrinsics"][i, v]
            assert (k[0, 0], k[1, 1], k[0, 2], k[1, 2]) == (cam["fx"], cam["fy"], cam["cx"], cam["cy"])
            assert (maps["fx"], maps["fy"], maps["cx"], maps["cy"]) == (cam["fx"], cam["fy"], cam["cx"], cam["cy"])
            np.testing.assert_array_equal(out["extrinsics"][i, v].ravel(), cam["camera_from_hand"])
            np.testing.assert_array_equal(out["extrinsics"][i, v], maps["camera_from_hand"])
            np.testing.assert_array_equal(out["keypoints_camera"][i, v], view["keypoints_camera"])
            for j, p in enumerate(view["keypoints_2d"]):
                if p is None:
                    assert np.isnan(out["keypoints_2d"][i, v, j]).all()
                else:
                    assert list(out["keypoints_2d"][i, v, j]) == p
            assert list(out["visible"][i, v]) == view["visible"]
            box = view["bbox"] if view["bbox"] is not None else [-1, -1, -1, -1]
            assert list(out["bbox"][i, v]) == box


def test_render_and_meshes_equal_generate_for_a_pose_file(cli, source_dir, tmp_path):
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", "back,palm,tips",
        "--size", "96x80", "--mesh", "npy", "--maps", "exr,png16", "--backend", "tbb",
        "--tess", "6", "--quiet")
    records = handsynth.read_manifest(out_dir)
    assert len(records) == 13  # data/gestures.csv
    dofs = handsynth.dofs()
    poses = np.array([[r["dofs"][d] for d in dofs] for r in records], dtype=np.float32)
    synth = handsynth.Synthesizer(tess=6, backend="tbb")
    out = synth.render(poses, cameras="back,palm,tips", size=(96, 80), meshes=True)
    assert out["depth"].shape == (13, 3, 80, 96)
    _views_equal(out, records, out_dir)
    # Meshes: the batched arrays, byte for byte.
    assert out["vertices"].tobytes() == handsynth.read_batch(out_dir, "vertices").tobytes()
    assert out["mesh_normals"].tobytes() == handsynth.read_batch(out_dir, "normals").tobytes()
    mesh = synth.meshes(poses)
    assert mesh["vertices"].tobytes() == out["vertices"].tobytes()
    np.testing.assert_array_equal(mesh["faces"], handsynth.read_batch(out_dir, "faces"))
    np.testing.assert_array_equal(mesh["part_ids"], handsynth.read_batch(out_dir, "part_ids"))
    # The 16-bit PNG depth is the float depth in whole millimetres (0: background).
    png = handsynth.read_depth_png16(os.path.join(out_dir, records[0]["views"][0]["depth_png16"]))
    depth = out["depth"][0, 0]
    hand = np.isfinite(depth)
    assert (np.isinf(png) == ~hand).all()
    assert np.abs(png[hand] - depth[hand]).max() <= 0.5


def test_sampled_run_with_shapes_both_hands_and_sampled_cameras_equals_generate(cli, tmp_path):
    out_dir = tmp_path / "run"
    cli("generate", "--sample", "prior", "--count", "7", "--seed", "5", "--shapes", "sample",
        "--hand", "both", "--views", "2", "--camera-seed", "7", "--camera-setup", "desk",
        "--size", "64x64", "--mesh", "npy", "--joint-order", "rhd21", "--backend", "tbb",
        "--quiet", "--out", out_dir)
    records = handsynth.read_manifest(out_dir)
    drawn = handsynth.sample(7, mode="prior", seed=5, shapes="sample")
    assert [r["id"] for r in records] == drawn["ids"]
    for r, shape in zip(records, drawn["shapes"]):
        written = [r["shape"][n[len("shape_"):]] for n in handsynth.shape_factors()]
        np.testing.assert_array_equal(np.asarray(written, dtype=np.float32), shape)
    synth = handsynth.Synthesizer(backend="tbb", hand="both", joint_order="rhd21")
    out = synth.render(drawn["poses"], shapes=drawn["shapes"], views=2, camera_seed=7,
                       camera_setup="desk", size=(64, 64), side_seed=5, meshes=True)
    assert out["left"].any() and not out["left"].all()  # both sides among 7 poses
    _views_equal(out, records, out_dir)
    assert out["vertices"].tobytes() == handsynth.read_batch(out_dir, "vertices").tobytes()


def test_a_range_of_samples_is_those_rows_of_the_whole_draw():
    whole = handsynth.sample(12, mode="gestures", seed=9)
    part = handsynth.sample(5, mode="gestures", seed=9, first=4)
    assert part["poses"].tobytes() == whole["poses"][4:9].tobytes()
    assert part["ids"] == whole["ids"][4:9]


@pytest.mark.skipif(not handsynth.OPENCL_BUILT_IN, reason="built without OpenCL")
def test_opencl_meshes_agree_with_tbb_within_float_rounding():
    poses = handsynth.sample(4, seed=2)["poses"]
    try:
        cl = handsynth.Synthesizer(backend="opencl")
    except handsynth.Error as e:
        if os.environ.get("HANDSYNTH_REQUIRE_OPENCL") == "1":
            raise
        pytest.skip(f"no OpenCL device: {e}")
    a = cl.meshes(poses)["vertices"]
    b = handsynth.Synthesizer(backend="tbb").meshes(poses)["vertices"]
    # README "Back ends agree": within 1e-3 mm.
    assert np.abs(a - b).max() < 1e-3


def test_bad_input_names_row_and_column():
    synth = handsynth.Synthesizer(backend="tbb")
    poses = handsynth.rest_pose(count=3)
    poses[2, handsynth.dofs().index("index_pip_flex")] = 500.0
    with pytest.raises(handsynth.Error, match=r"row 3, column 'index_pip_flex'"):
        synth.meshes(poses)
    poses[2] = handsynth.rest_pose()
    poses[1, 0] = math.nan
    with pytest.raises(handsynth.Error, match="row 2.*not finite"):
        synth.render(poses)
    with pytest.raises(handsynth.Error, match="expected shape"):
        synth.meshes(np.zeros((2, 25), dtype=np.float32))
    with pytest.raises(handsynth.Error, match="camera"):
        synth.render(handsynth.rest_pose(count=1), cameras="nowhere")
    with pytest.raises(handsynth.Error):
        handsynth.Synthesizer(profile="no-such-profile")
    # clamp=True clamps instead, as --clamp does.
    clamped = handsynth.Synthesizer(backend="tbb", clamp=True)
    bad = handsynth.rest_pose(count=1)
    bad[0, handsynth.dofs().index("index_pip_flex")] = 500.0
    ok = handsynth.rest_pose(count=1)
    ok[0, handsynth.dofs().index("index_pip_flex")] = handsynth.profile()["upper"][
        handsynth.dofs().index("index_pip_flex")]
    assert clamped.meshes(bad)["vertices"].tobytes() == clamped.meshes(ok)["vertices"].tobytes()


def test_keypoint_orders_convert_both_ways():
    kp = np.random.default_rng(0).normal(size=(4, 21, 3))
    rhd = handsynth.convert_keypoints(kp, "mediapipe21", "rhd21")
    np.testing.assert_array_equal(rhd, kp[:, handsynth.joint_order("rhd21")])
    np.testing.assert_array_equal(handsynth.convert_keypoints(rhd, "rhd21", "mediapipe21"), kp)
    ho3d = handsynth.convert_keypoints(rhd, "rhd21", "ho3d21")
    np.testing.assert_array_equal(ho3d, kp[:, handsynth.joint_order("ho3d21")])


def test_dofs_profiles_and_data_dir():
    assert len(handsynth.dofs()) == handsynth.NUM_DOFS == 26
    assert {"default", "paper", "tubes"} <= set(handsynth.profiles())
    p = handsynth.profile("paper")
    assert p["name"] == "paper" and (p["lower"] <= p["rest"]).all() and (p["rest"] <= p["upper"]).all()
    assert handsynth.data_dir()[1] in ("source tree", "installed", "environment")
