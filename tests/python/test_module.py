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
    out = synth.render(poses, cameras="back,palm,tips", height=80, width=96, meshes=True)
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


def test_penetration_of_meshes_and_render_is_the_manifests(cli, tmp_path):
    # Unchecked uniform draws (many penetrate), shaped, both hands: the module measures what
    # the manifest records (it rounds to 0.01 mm), once per pose for every output.
    out_dir = tmp_path / "run"
    cli("generate", "--sample", "uniform", "--count", "24", "--seed", "3", "--shapes", "sample",
        "--hand", "both", "--max-penetration", "0", "--mesh", "none", "--maps", "none",
        "--backend", "tbb", "--quiet", "--out", out_dir)
    records = handsynth.read_manifest(out_dir)
    drawn = handsynth.sample(24, mode="uniform", seed=3, shapes="sample", max_penetration_mm=0)
    synth = handsynth.Synthesizer(backend="tbb", hand="both")
    mesh = synth.meshes(drawn["poses"], shapes=drawn["shapes"], side_seed=3, penetration=True)
    assert "penetration_mm" not in synth.meshes(drawn["poses"][:1])
    depth, bodies = mesh["penetration_mm"], mesh["penetration_bodies"]
    assert depth.shape == (24,) and depth.dtype == np.float64
    assert bodies.shape == (24, 2) and bodies.dtype == np.int8
    names = handsynth.body_names()
    assert names == ["thumb", "index", "middle", "ring", "little", "palm"]
    assert mesh["left"].any() and not mesh["left"].all()
    deep = 0
    for i, r in enumerate(records):
        assert "%.2f" % depth[i] == "%.2f" % r["penetration_mm"]
        if depth[i] > 0:
            deep += 1
            assert [names[b] for b in bodies[i]] == r["penetration_bodies"]
        else:
            assert list(bodies[i]) == [-1, -1] and r["penetration_bodies"] == []
    assert deep >= 3, "too few penetrating draws to test"
    view = synth.render(drawn["poses"][:4], shapes=drawn["shapes"][:4], side_seed=3, size=16,
                        penetration=True)
    assert view["penetration_mm"].tobytes() == depth[:4].tobytes()
    assert view["penetration_bodies"].tobytes() == bodies[:4].tobytes()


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
    # docs/architecture.md "Back ends": within 1e-3 mm.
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


def test_coupled_limit_names_row_and_both_dofs():
    # The default profile's little_dip_flex maximum falls with little_pip_flex (profile()'s
    # "coupled"); the array front end checks it with the readers' code.
    coupled = {c["dof"]: c for c in handsynth.profile()["coupled"]}
    little = coupled["little_dip_flex"]
    assert little["by"] == "little_pip_flex"
    assert handsynth.profile("paper")["coupled"] == []
    pip, dip = handsynth.dofs().index("little_pip_flex"), handsynth.dofs().index("little_dip_flex")
    at_110 = little["upper"][-1][1]  # constant beyond the last point (PIP <= 110 there)
    assert little["upper"][-1][0] <= 110
    poses = handsynth.rest_pose(count=2)
    poses[1, pip], poses[1, dip] = 110.0, at_110 + 1.0
    with pytest.raises(handsynth.Error,
                       match=r"row 2, columns 'little_dip_flex' and 'little_pip_flex'"):
        handsynth.Synthesizer(backend="tbb").meshes(poses)
    ok = poses.copy()
    ok[1, dip] = at_110
    clamped = handsynth.Synthesizer(backend="tbb", clamp=True)
    assert clamped.meshes(poses)["vertices"].tobytes() == clamped.meshes(ok)["vertices"].tobytes()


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


def test_sample_ranges_are_64_bit_indices_and_refused_past_them():
    with pytest.raises(ValueError, match=r"first.*2\*\*64 - 1"):
        handsynth.sample(2, first=2**64 - 1)
    with pytest.raises(ValueError, match="first"):
        handsynth.sample(2, first=2**64 - 2)  # index 2**64 - 1 + 1 would wrap to 0
    for kw, name in (({"count": -1}, "count"), ({"count": 1, "first": -5}, "first"),
                     ({"count": 1, "seed": -1}, "seed"), ({"count": 1, "seed": 2**64}, "seed")):
        with pytest.raises(ValueError, match=name):
            handsynth.sample(**kw)
    with pytest.raises(TypeError, match="count"):
        handsynth.sample(2.5)
    # The last index itself is drawable, and equals the same row of a two-sample draw.
    last = handsynth.sample(1, first=2**64 - 2, seed=3)
    pair = handsynth.sample(2, first=2**64 - 3, seed=3)
    assert last["poses"].tobytes() == pair["poses"][1:].tobytes()
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    with pytest.raises(ValueError, match="first_index"):
        synth.meshes(handsynth.rest_pose(count=2), first_index=2**64 - 1)
    with pytest.raises(ValueError, match="first_index"):
        synth.render(handsynth.rest_pose(count=1), first_index=-1)


def test_camera_options_need_sampled_views_and_messages_name_no_flags():
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    pose = handsynth.rest_pose(count=1)
    cases = [
        (lambda: synth.render(pose, camera_setup="moon"), "camera_setup="),
        (lambda: synth.render(pose, fit=0.8), "fit="),
        (lambda: synth.render(pose, min_pixels=4), "min_pixels="),
        (lambda: synth.render(pose, camera_seed=3), "camera_seed="),
        (lambda: synth.render(pose, views=2, camera_setup="moon"), "camera_setup="),
        (lambda: synth.render(pose, views=2, cameras="back"), "cameras="),
        (lambda: synth.render(pose, views=2, fit=2.0), "fit="),
        (lambda: synth.render(pose, views=2, fit=0.1, min_pixels=200), "min_pixels="),
        (lambda: handsynth.sample(5, mode="sequence"), "frames="),
        (lambda: handsynth.sample(1, rotation_deg=500), "rotation_deg="),
        (lambda: handsynth.sample(1, max_attempts=0), "max_attempts="),
        (lambda: handsynth.sample(1, mode="nope"), "mode="),
        (lambda: handsynth.sample(1, mode="gestures", weights={"nope": 1}), "weights="),
        (lambda: handsynth.Synthesizer(joint_order="nope"), "joint_order="),
    ]
    for call, name in cases:
        with pytest.raises(handsynth.Error) as e:
            call()
        assert name in str(e.value), str(e.value)
        assert "--" not in str(e.value), str(e.value)
    assert handsynth._handsynth.python_wording(
        "--min-pixels 5 with --fit 0.5 (see --dip-ratio)") == \
        "min_pixels= 5 with fit= 0.5 (see dip_pip_ratio=)"
    # The sampled cameras themselves are unchanged: views= with its options still renders.
    assert synth.render(pose, views=2, camera_setup="desk", fit=0.5, camera_seed=1,
                        height=16, width=16)["depth"].shape == (1, 2, 16, 16)


def test_sizes_are_height_then_width_and_never_transposed():
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    pose = handsynth.rest_pose(count=1)
    out = synth.render(pose, height=40, width=48)
    assert out["depth"].shape == (1, 1, 40, 48)
    assert out["intrinsics"][0, 0, 0, 2] == 24 and out["intrinsics"][0, 0, 1, 2] == 20  # cx, cy
    assert synth.render(pose, size=32)["depth"].shape == (1, 1, 32, 32)
    assert synth.render(pose, size=(32, 32))["depth"].shape == (1, 1, 32, 32)
    with pytest.raises(ValueError, match="height= and width="):
        synth.render(pose, size=(48, 40))  # ambiguous: refused, not read either way
    with pytest.raises(ValueError, match="not both"):
        synth.render(pose, size=32, height=32)


def test_faces_are_int64_for_torch():
    torch = pytest.importorskip("torch")
    mesh = handsynth.Synthesizer(tess=4, backend="tbb").meshes(handsynth.rest_pose(count=1))
    assert mesh["faces"].dtype == mesh["faces_left"].dtype == np.int64
    triangles = torch.from_numpy(mesh["vertices"][0])[torch.from_numpy(mesh["faces"])]
    assert triangles.shape == (len(mesh["faces"]), 3, 3)
    assert 0 <= mesh["faces"].min() and mesh["faces"].max() < mesh["vertices"].shape[1]


def test_radians_passed_as_degrees_warn_and_degrees_do_not():
    import warnings
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    poses = handsynth.sample(4, seed=3)["poses"]
    angles = [i for i, d in enumerate(handsynth.dofs()) if handsynth.dof_units()[d] == "deg"]
    radians = poses.copy()
    radians[:, angles] = np.radians(poses[:, angles])
    with pytest.warns(RuntimeWarning, match="radians"):
        synth.meshes(radians)
    with pytest.warns(RuntimeWarning, match="radians"):
        synth.render(radians, height=8, width=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        synth.meshes(poses)
        synth.meshes(handsynth.rest_pose(count=2))


def test_type_errors_name_the_argument_not_the_poses():
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    poses = handsynth.sample(300, seed=1)["poses"]
    for call, name in ((lambda: synth.render(poses, views="2"), "views"),
                       (lambda: synth.render(poses, cameras=3), "cameras"),
                       (lambda: synth.render(poses, height=2.5, width=8), "height"),
                       (lambda: synth.meshes(poses, first_index="0"), "first_index"),
                       (lambda: synth.meshes([["a"] * 26]), "poses"),
                       (lambda: handsynth.Synthesizer(tess="8"), "tess")):
        with pytest.raises(TypeError) as e:
            call()
        message = str(e.value)
        assert message.startswith(name) and len(message) < 200 and "array(" not in message, message


def test_draw_keypoints_draws_bones_and_points_over_the_image():
    kp = np.full((21, 2), np.nan)
    kp[0] = (10, 30)  # wrist
    kp[5] = (30, 30)  # index MCP: bone 0-5 horizontal at y = 30
    kp[8] = (30, 5)   # index tip, no bone to it (6, 7 missing)
    depth = np.full((40, 50), np.inf, dtype=np.float32)
    picture = handsynth.draw_keypoints(depth, kp, radius=1)
    assert picture.shape == (40, 50, 3) and picture.dtype == np.uint8
    assert picture[30, 20].any()          # on the bone 0-5
    assert picture[30, 10].any() and picture[5, 30].any()  # the points
    assert not picture[15, 30].any()      # between 5 and 8: no bone (6, 7 not given)
    assert not picture[0, 0].any()        # background stays black
    hidden = handsynth.draw_keypoints(depth, kp, visible=np.arange(21) != 8, radius=1)
    assert not hidden[5, 30].any()        # an invisible point is not drawn
    # The same picture from a dataset item's (1, H, W) tensor and rhd21-ordered points.
    torch = pytest.importorskip("torch")
    rhd = handsynth.convert_keypoints(kp, "mediapipe21", "rhd21")
    again = handsynth.draw_keypoints(torch.from_numpy(depth)[None], torch.from_numpy(rhd),
                                     joint_order="rhd21", radius=1)
    np.testing.assert_array_equal(again, picture)


def test_render_with_a_sensor_equals_generate_with_it(cli, source_dir, tmp_path):
    """render(sensor=...) gives generate --sensor's numbers: the EXR's Z.sensor bit for bit,
    the sensor PNG in whole millimetres, and valid where it is positive; HandDataset and
    SynthesizedDataset items carry depth_sensor and valid."""
    import torch
    from handsynth.torch import HandDataset
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    camera = str(tmp_path / "near.json")  # 450 mm above the back of the hand, fingers up
    with open(camera, "w") as f:
        f.write('{"name": "near", "fx": 110, "fy": 110, "cx": 48, "cy": 40, '
                '"camera_from_hand": [1, 0, 0, 0, 0, 0, 1, 80, 0, -1, 0, 450, 0, 0, 0, 1]}')
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", camera, "--size",
        "96x80", "--mesh", "none", "--maps", "exr", "--backend", "tbb", "--tess", "6",
        "--sensor", "kinect-v1", "--sensor-seed", "9", "--quiet")
    records = handsynth.read_manifest(out_dir)
    dofs = handsynth.dofs()
    poses = np.array([[r["dofs"][d] for d in dofs] for r in records], dtype=np.float32)
    synth = handsynth.Synthesizer(tess=6, backend="tbb")
    out = synth.render(poses, cameras=camera, height=80, width=96, sensor="kinect-v1",
                       sensor_seed=9)
    assert out["depth_sensor"].shape == out["depth"].shape == (13, 1, 80, 96)
    np.testing.assert_array_equal(out["valid"], out["depth_sensor"] > 0)
    assert out["valid"].any() and not out["valid"].all()
    for i, record in enumerate(records):
        view = record["views"][0]
        maps = handsynth.read_maps(os.path.join(out_dir, view["file"]))
        assert out["depth_sensor"][i, 0].tobytes() == maps["depth_sensor"].tobytes()
        png = handsynth.read_depth_png16(os.path.join(out_dir, view["depth_sensor_png16"]))
        measured = out["valid"][i, 0]
        assert (np.isfinite(png) == measured).all()
        assert np.abs(png[measured] - out["depth_sensor"][i, 0][measured]).max() <= 0.5
    # Another seed, other noise; no sensor, no sensor arrays.
    other = synth.render(poses[:2], cameras=camera, height=80, width=96, sensor="kinect-v1",
                         sensor_seed=10)
    assert other["depth_sensor"].tobytes() != out["depth_sensor"][:2].tobytes()
    assert "depth_sensor" not in synth.render(poses[:1], cameras=camera, height=80, width=96)
    with pytest.raises(ValueError, match="unknown sensor 'kinect-v9'"):
        synth.render(poses[:1], cameras=camera, height=80, width=96, sensor="kinect-v9")
    # A background: the same maps as generate --background wall (depth, part and sensor).
    walled = tmp_path / "walled"
    cli("generate", "--poses", poses_csv, "--out", walled, "--camera", camera, "--size",
        "96x80", "--mesh", "none", "--maps", "exr", "--backend", "tbb", "--tess", "6",
        "--sensor", "kinect-v1", "--sensor-seed", "9", "--background", "wall", "--quiet")
    wall = synth.render(poses[:3], cameras=camera, height=80, width=96, sensor="kinect-v1",
                        sensor_seed=9, background="wall")
    for i, record in enumerate(handsynth.read_manifest(walled)[:3]):
        maps = handsynth.read_maps(os.path.join(walled, record["views"][0]["file"]))
        assert wall["depth"][i, 0].tobytes() == maps["depth"].tobytes()
        assert wall["depth_sensor"][i, 0].tobytes() == maps["depth_sensor"].tobytes()
        np.testing.assert_array_equal(wall["part"][i, 0], maps["part"])
        assert (maps["part"] == len(handsynth.part_names())).sum() > maps["part"].size // 4
    with pytest.raises(ValueError, match="unknown background 'floor'"):
        synth.render(poses[:1], cameras=camera, height=80, width=96, background="floor")
    # The datasets' items.
    item = HandDataset(str(out_dir))[3]
    np.testing.assert_array_equal(item["depth_sensor"][0].numpy(), out["depth_sensor"][3, 0])
    np.testing.assert_array_equal(item["valid"][0].numpy(), out["valid"][3, 0])
    from handsynth.torch import SynthesizedDataset
    streamed = next(iter(SynthesizedDataset(2, seed=4, render={
        "cameras": camera, "height": 80, "width": 96, "sensor": "nguyen", "sensor_seed": 1})))
    assert streamed["depth_sensor"].shape == streamed["depth"].shape == (1, 80, 96)
    assert streamed["valid"].dtype == torch.bool and streamed["valid"].any()


def test_render_object_equals_generate_object(cli, source_dir, tmp_path):
    """render(object=...) gives generate --object's maps, amodal part maps and object records;
    HandDataset's and SynthesizedDataset's items carry part_amodal."""
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", "palm", "--size",
        "96x80", "--mesh", "none", "--maps", "exr", "--backend", "tbb", "--object", "mixed",
        "--sensor-seed", "4", "--quiet")
    records = handsynth.read_manifest(out_dir)
    dofs = handsynth.dofs()
    poses = np.array([[r["dofs"][d] for d in dofs] for r in records], dtype=np.float32)
    synth = handsynth.Synthesizer(backend="tbb")
    out = synth.render(poses, cameras="palm", height=80, width=96, object="mixed", sensor_seed=4)
    plain = synth.render(poses, cameras="palm", height=80, width=96)
    assert "part_amodal" not in plain
    object_id = handsynth.part_names().__len__() + 1
    assert (out["part"] == object_id).any()
    assert np.array_equal(out["part_amodal"], plain["part"])
    for i, record in enumerate(records):
        maps = handsynth.read_maps(os.path.join(out_dir, record["views"][0]["file"]))
        assert out["depth"][i, 0].tobytes() == maps["depth"].tobytes()
        assert np.array_equal(out["part"][i, 0], maps["part"])
        assert np.array_equal(out["part_amodal"][i, 0], maps["part_amodal"])
        o = record["object"]
        assert out["object_kind"][i] == o["kind"]
        assert out["object_placement"][i] == o["placement"]
        size = np.zeros(3)
        size[:len(o["size_mm"])] = o["size_mm"]
        assert np.array_equal(out["object_size"][i], size)
        assert np.array_equal(out["object_centre"][i], o["centre_mm"])
        assert np.array_equal(out["object_rotation"][i].ravel(), o["rotation"])
        assert out["object_clearance"][i] == o["clearance_mm"]
    from handsynth.torch import HandDataset, SynthesizedDataset
    item = HandDataset(out_dir)[0]
    assert np.array_equal(item["part_amodal"].numpy(), plain["part"][0, 0])
    synthesized = SynthesizedDataset(2, seed=3, render={"cameras": "palm", "height": 64,
                                                        "width": 64, "object": "sphere"})
    for item in synthesized:
        assert item["part_amodal"].shape == (64, 64)
    with pytest.raises(ValueError, match="unknown object 'teapot'"):
        synth.render(poses[:1], cameras="palm", object="teapot")


def test_render_grasp_equals_generate_grasp(cli, source_dir, tmp_path):
    """render(object=..., grasp=True) gives generate --grasp's closed poses, maps and contacts."""
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", "palm", "--size",
        "64x64", "--mesh", "none", "--maps", "exr", "--backend", "tbb", "--object", "mixed",
        "--grasp", "--quiet")
    records = handsynth.read_manifest(out_dir)
    dofs = handsynth.dofs()
    synth = handsynth.Synthesizer(backend="tbb")
    import csv
    with open(poses_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    poses = np.array([[float(r[d]) for d in dofs] for r in rows], dtype=np.float32)
    out = synth.render(poses, cameras="palm", height=64, width=64, object="mixed", grasp=True)
    assert not np.array_equal(out["poses"], poses)  # closed
    for i, record in enumerate(records):
        assert out["poses"][i].tolist() == [np.float32(record["dofs"][d]) for d in dofs]
        maps = handsynth.read_maps(os.path.join(out_dir, record["views"][0]["file"]))
        assert out["depth"][i, 0].tobytes() == maps["depth"].tobytes()
        contacts = record["object"]["contacts"]
        for c in range(5):
            assert out["contacts"][i, c].tolist() == contacts[c]["point_mm"]
            assert out["contact_gaps"][i, c] == contacts[c]["gap_mm"]
            assert bool(out["touching"][i, c]) == contacts[c]["touching"]
    with pytest.raises(ValueError, match="give object= too"):
        synth.render(poses[:1], cameras="palm", grasp=True)


def test_render_two_hands_equals_generate_two_hands(cli, source_dir, tmp_path):
    """render(hands=2) gives generate --hands 2's maps, 42 keypoints, boxes and second hands."""
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", "palm", "--size",
        "64x64", "--mesh", "none", "--backend", "tbb", "--hands", "2", "--sensor-seed", "6",
        "--quiet")
    records = handsynth.read_manifest(out_dir)
    dofs = handsynth.dofs()
    poses = np.array([[r["dofs"][d] for d in dofs] for r in records], dtype=np.float32)
    synth = handsynth.Synthesizer(backend="tbb")
    out = synth.render(poses, cameras="palm", height=64, width=64, hands=2, sensor_seed=6)
    assert out["keypoints_2d"].shape == (len(records), 1, 42, 2)
    for i, record in enumerate(records):
        view = record["views"][0]
        maps = handsynth.read_maps(os.path.join(out_dir, view["file"]))
        assert out["depth"][i, 0].tobytes() == maps["depth"].tobytes()
        assert np.array_equal(out["part"][i, 0], maps["part"])
        assert out["visible"][i, 0].tolist() == view["visible"]
        assert out["bbox"][i, 0].tolist() == (view["bbox"] or [-1] * 4)
        assert out["bbox_left"][i, 0].tolist() == (view["bbox_left"] or [-1] * 4)
        second = record["second_hand"]
        assert out["second_poses"][i].tolist() == [np.float32(second["dofs"][d]) for d in dofs]
        assert out["second_arrangement"][i] == second["arrangement"]
    with pytest.raises(ValueError, match="hands"):
        synth.render(poses[:1], cameras="palm", hands=3)


def test_hand_dataset_over_a_two_hand_run(cli, source_dir, tmp_path):
    """HandDataset over a generate --hands 2 run: every item has both hands' 42 keypoints, as
    the manifest (right 21, then left 21)."""
    from handsynth.torch import HandDataset
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--camera", "palm", "--size",
        "48x48", "--mesh", "none", "--backend", "tbb", "--hands", "2", "--quiet")
    records = handsynth.read_manifest(out_dir)
    items = HandDataset(out_dir)
    assert len(items) == len(records)
    for i, record in enumerate(records):
        item = items[i]
        assert tuple(item["keypoints_3d"].shape) == (42, 3)
        assert tuple(item["keypoints_2d"].shape) == (42, 2)
        assert item["visible"].tolist() == record["views"][0]["visible"]
        assert np.allclose(item["keypoints_3d"].numpy(), np.array(record["keypoints_hand"]),
                           atol=1e-4)


def test_render_arm_equals_generate_arm(cli, source_dir, tmp_path):
    """render(arm=...) gives generate --arm's maps; with sampled cameras the default is the long
    arm, which differs from the stub at forearm pixels only."""
    poses_csv = os.path.join(source_dir, "data", "gestures.csv")
    out_dir = tmp_path / "run"
    cli("generate", "--poses", poses_csv, "--out", out_dir, "--views", "1", "--camera-setup",
        "egocentric", "--size", "96x80", "--mesh", "none", "--maps", "exr", "--backend", "tbb",
        "--tess", "6", "--arm", "stub", "--quiet")
    records = handsynth.read_manifest(out_dir)
    dofs = handsynth.dofs()
    poses = np.array([[r["dofs"][d] for d in dofs] for r in records], dtype=np.float32)
    synth = handsynth.Synthesizer(tess=6, backend="tbb")
    kw = dict(views=1, camera_setup="egocentric", camera_seed=0, height=80, width=96)
    stub = synth.render(poses, arm="stub", **kw)
    for i, record in enumerate(records):
        maps = handsynth.read_maps(os.path.join(out_dir, record["views"][0]["file"]))
        assert stub["depth"][i, 0].tobytes() == maps["depth"].tobytes()
    longer = synth.render(poses, **kw)
    forearm = handsynth.part_names().index("forearm")
    differ = (stub["part"] != longer["part"]) | (stub["depth"] != longer["depth"])
    assert differ.any()
    assert ((stub["part"] == forearm) | (longer["part"] == forearm))[differ].all()
    with pytest.raises(ValueError, match="unknown arm 'elbow'"):
        synth.render(poses[:1], arm="elbow", **kw)
