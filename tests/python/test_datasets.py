"""handsynth.torch: HandDataset items against the manifest and the map files; the
SynthesizedDataset's items against a generated directory of the same samples; workers' sample
sets disjoint; the same seed, the same stream."""

import json
import math
import os

import numpy as np
import pytest

torch = pytest.importorskip("torch")
from torch.utils.data import DataLoader  # noqa: E402

import handsynth  # noqa: E402
from handsynth.torch import HandDataset, SynthesizedDataset, split_of  # noqa: E402

SAMPLED = ["--sample", "prior", "--seed", "11", "--views", "2", "--camera-seed", "3",
           "--fit", "0.8", "--size", "48x40", "--tess", "4", "--mesh", "none", "--backend", "tbb",
           "--quiet"]


@pytest.fixture(scope="module")
def sampled_run(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("sampled") / "run"
    run_cli("generate", *SAMPLED, "--count", "12", "--out", out)
    return out


def _synthesized(length, seed=11, **kw):
    return SynthesizedDataset(
        length, seed=seed, mode="prior", synthesizer={"tess": 4, "backend": "tbb"},
        render={"views": 2, "camera_seed": 3, "fit": 0.8, "height": 40, "width": 48}, **kw)


def _assert_items_equal(a, b, half_normals=False):
    """Equal items; half_normals: b's normals were stored as HALF (the EXR default), so a's
    float32 normals are compared rounded to half."""
    assert a.keys() == b.keys()
    if half_normals:
        a = dict(a, normals=a["normals"].half().float())
    for key in a:
        assert a[key].dtype == b[key].dtype, key
        assert torch.equal(torch.nan_to_num(a[key]), torch.nan_to_num(b[key])), key
        assert torch.equal(torch.isnan(a[key]) if a[key].is_floating_point() else a[key] * 0,
                           torch.isnan(b[key]) if b[key].is_floating_point() else b[key] * 0), key


def test_hand_dataset_items_match_the_manifest_and_maps(sampled_run):
    data = HandDataset(sampled_run)
    records = handsynth.read_manifest(sampled_run)
    assert len(data) == 12 * 2
    for i in (0, 5, 23):
        item = data[i]
        record = records[i // 2]
        view = record["views"][i % 2]
        assert int(item["index"]) == record["index"] and int(item["view"]) == i % 2
        maps = handsynth.read_maps(os.path.join(sampled_run, view["file"]))
        depth = maps["depth"].copy()
        depth[np.isinf(depth)] = 0.0
        assert item["depth"].shape == (1, 40, 48)
        np.testing.assert_array_equal(item["depth"][0].numpy(), depth)
        np.testing.assert_array_equal(item["normals"].numpy(),
                                      np.moveaxis(maps["normals"].astype(np.float32), -1, 0))
        np.testing.assert_array_equal(item["part"].numpy(), maps["part"].astype(np.int64))
        kp2 = np.array([[math.nan] * 2 if p is None else p for p in view["keypoints_2d"]],
                       dtype=np.float32)
        np.testing.assert_array_equal(item["keypoints_2d"].numpy(), kp2)
        np.testing.assert_array_equal(item["keypoints_camera"].numpy(),
                                      np.asarray(view["keypoints_camera"], dtype=np.float32))
        np.testing.assert_array_equal(item["keypoints_3d"].numpy(),
                                      np.asarray(record["keypoints_hand"], dtype=np.float32))
        assert item["visible"].tolist() == view["visible"]
        assert item["bbox"].tolist() == (view["bbox"] or [-1, -1, -1, -1])
        np.testing.assert_array_equal(item["extrinsics"].numpy().ravel(),
                                      np.asarray(view["camera"]["camera_from_hand"], np.float32))


def test_splits_are_named_disjoint_deterministic_and_per_pose(sampled_run):
    splits = {"train": 0.5, "val": 0.25, "test": 0.25}
    parts = {name: HandDataset(sampled_run, split=name, splits=splits, split_seed=4)
             for name in splits}
    seen = [tuple(it) for part in parts.values() for it in part.items]
    assert sorted(seen) == sorted(HandDataset(sampled_run).items)  # a partition of the items
    for name, part in parts.items():
        for index, _ in part.items:
            assert split_of(index, splits, 4) == name  # by pose: both views together
    again = HandDataset(sampled_run, split="val", splits=splits, split_seed=4)
    assert again.items == parts["val"].items
    # The fractions hold over many poses (the hash is uniform).
    counts = {name: 0 for name in splits}
    for index in range(20000):
        counts[split_of(index, splits, 4)] += 1
    assert abs(counts["train"] / 20000 - 0.5) < 0.02 and abs(counts["test"] / 20000 - 0.25) < 0.02
    with pytest.raises(ValueError):
        HandDataset(sampled_run, split="nope")


def test_hand_dataset_with_workers_gives_the_same_batches(sampled_run):
    data = HandDataset(sampled_run)
    serial = list(DataLoader(data, batch_size=4, num_workers=0))
    forked = list(DataLoader(data, batch_size=4, num_workers=2))
    assert len(serial) == len(forked) == 6
    for a, b in zip(serial, forked):
        _assert_items_equal(a, b)


def test_synthesized_items_equal_the_generated_directory(sampled_run):
    from_disk = HandDataset(sampled_run)
    synthesized = list(_synthesized(24, block=5))
    assert len(synthesized) == 24
    for i, item in enumerate(synthesized):
        _assert_items_equal(item, from_disk[i], half_normals=True)


def test_workers_draw_disjoint_samples_and_one_seed_gives_one_stream():
    data = _synthesized(40, block=3)
    blocks = [set(range(f, f + c)) for w in range(3) for f, c in data.blocks(w, 3)]
    union = set().union(*blocks)
    assert sum(len(b) for b in blocks) == len(union) == 20  # disjoint, every pose once
    loader = DataLoader(data, batch_size=None, num_workers=2)
    first = list(loader)
    indices = [int(it["index"]) * 2 + int(it["view"]) for it in first]
    assert sorted(indices) == list(range(40))  # no sample twice across the two workers
    second = list(DataLoader(_synthesized(40, block=3), batch_size=None, num_workers=2))
    for a, b in zip(first, second):
        _assert_items_equal(a, b)
    other = list(DataLoader(_synthesized(40, seed=12, block=3), batch_size=None, num_workers=2))
    assert not torch.equal(other[0]["keypoints_3d"], first[0]["keypoints_3d"])


def test_each_epoch_draws_new_samples():
    data = _synthesized(8, block=4)
    epoch0 = sorted(int(it["index"]) for it in data)
    data.set_epoch(1)
    epoch1 = sorted(int(it["index"]) for it in data)
    assert epoch0 == [0, 0, 1, 1, 2, 2, 3, 3] and epoch1 == [4, 4, 5, 5, 6, 6, 7, 7]


def test_hand_dataset_reads_shards_side_by_side_and_merged(sampled_run, tmp_path):
    from conftest import run_cli
    shards = tmp_path / "shards"
    for i in range(3):
        run_cli("generate", *SAMPLED, "--count", "12", "--shard", f"{i}/3", "--out", shards)
    whole = HandDataset(sampled_run)
    for directory in (shards, None):
        if directory is None:
            run_cli("merge", shards)
            directory = shards
        data = HandDataset(directory)
        assert data.items == whole.items
        for i in (0, 13, 23):
            _assert_items_equal(data[i], whole[i])


def test_a_dataset_iterated_in_the_parent_then_forked_gives_the_same_items():
    data = _synthesized(8, block=2)
    in_parent = list(data)  # makes the parent's Synthesizer (and starts oneTBB) before the fork
    in_workers = sorted(DataLoader(data, batch_size=None, num_workers=2),
                        key=lambda it: (int(it["index"]), int(it["view"])))
    assert len(in_workers) == 8
    for a, b in zip(in_parent, in_workers):
        _assert_items_equal(a, b)


def _kp2(view):
    return np.array([[math.nan] * 2 if p is None else p for p in view["keypoints_2d"]],
                    dtype=np.float32)


@pytest.mark.parametrize("maps", ["none", "png16", "depth-exr"])
def test_hand_dataset_serves_runs_without_exr_maps(sampled_run, tmp_path, maps):
    """A keypoints-only run (maps none) gives keypoint items, a depth-only run (16-bit PNG or
    the depth-only EXR) depth items; both without normals and part, each view of the EXR run's
    keypoints, cameras and boxes."""
    from conftest import run_cli
    out = tmp_path / maps
    run_cli("generate", *SAMPLED, "--count", "12", "--maps", maps, "--out", out)
    data = HandDataset(out, background_depth=-1.0)
    whole = HandDataset(sampled_run, background_depth=-1.0)
    assert data.maps == maps and whole.maps == "exr"
    assert len(data) == len(whole) == 12 * 2
    keys = {"depth"} if maps != "none" else set()
    records = handsynth.read_manifest(out)
    for i in range(len(data)):
        item, full = data[i], whole[i]
        assert set(item) == set(full) - {"depth", "normals", "part"} | keys
        for key in set(item) - {"depth"}:
            assert torch.equal(torch.nan_to_num(item[key]), torch.nan_to_num(full[key])), key
        view = records[i // 2]["views"][i % 2]
        np.testing.assert_array_equal(item["keypoints_2d"].numpy(), _kp2(view))
        if maps == "none":
            continue
        assert item["depth"].shape == full["depth"].shape
        background = full["depth"] == -1.0
        assert torch.equal(item["depth"] == -1.0, background)
        if maps == "png16":  # whole millimetres: within 0.5 mm of the EXR's depth
            assert float((item["depth"] - full["depth"]).abs().max()) <= 0.5
        else:
            assert torch.equal(item["depth"], full["depth"])
    batch = next(iter(DataLoader(data, batch_size=4)))
    assert batch["keypoints_2d"].shape == (4, 21, 2)


def test_hand_dataset_refuses_records_without_views(sampled_run, tmp_path):
    """Records without views (nothing per view to serve) raise instead of giving 0 items."""
    out = tmp_path / "old"
    out.mkdir()
    with open(os.path.join(sampled_run, "manifest.jsonl")) as f:
        lines = [json.loads(line) for line in f]
    with open(out / "manifest.jsonl", "w") as f:
        for record in lines:
            record.pop("views")
            f.write(json.dumps(record) + "\n")
    with pytest.raises(ValueError, match="no views") as e:
        HandDataset(out)
    assert "--" not in str(e.value)  # no command-line flag named to a Python caller


def _indices(items):
    return sorted(int(it["index"]) for it in items)


def test_by_default_an_item_equals_what_generate_sample_seed_writes(tmp_path):
    # Every option at its default on both sides but the count and the sampled views (whose
    # camera seed defaults to the sampler's seed in generate).
    from conftest import run_cli
    out = tmp_path / "run"
    run_cli("generate", "--sample", "prior", "--seed", "11", "--views", "2", "--count", "3",
            "--quiet", "--out", out)
    from_disk = HandDataset(out)
    synthesized = list(SynthesizedDataset(6, seed=11, render={"views": 2}))
    assert len(synthesized) == len(from_disk) == 6
    for i, item in enumerate(synthesized):
        _assert_items_equal(item, from_disk[i], half_normals=True)


@pytest.mark.parametrize("persistent", [True, False])
def test_set_epoch_reaches_the_workers(persistent):
    data = _synthesized(8, block=1)
    loader = DataLoader(data, batch_size=None, num_workers=2, persistent_workers=persistent)
    epoch0 = _indices(loader)
    data.set_epoch(1)
    epoch1 = _indices(loader)
    data.set_epoch(3)
    epoch3 = _indices(loader)
    assert epoch0 == [0, 0, 1, 1, 2, 2, 3, 3]
    assert epoch1 == [4, 4, 5, 5, 6, 6, 7, 7]
    assert epoch3 == [12, 12, 13, 13, 14, 14, 15, 15]
    # Epochs do not advance on their own (documented): the same epoch again, the same items.
    assert _indices(loader) == epoch3


def test_sequence_mode_with_its_defaults_iterates_whole_sequences():
    data = SynthesizedDataset(40, seed=2, mode="sequence", synthesizer={"tess": 4},
                              render={"height": 16, "width": 16})
    assert data.block == 30
    items = list(data)
    assert [int(it["index"]) for it in items] == list(range(40))
    drawn = handsynth.sample(60, mode="sequence", seed=2)["poses"]
    for it in items:
        np.testing.assert_array_equal(it["dofs"].numpy(), drawn[int(it["index"])])
    forked = list(DataLoader(data, batch_size=None, num_workers=2))
    assert _indices(forked) == list(range(40))
    data.set_epoch(1)
    assert _indices(data) == list(range(60, 100))


@pytest.mark.parametrize("kw, match", [
    ({"block": -1}, "block"), ({"block": 0}, "block"), ({"block": 2.5}, "block"),
    ({"mode": "sequence", "block": 16}, "frames=30"), ({"mode": "nope"}, "mode"),
    ({"render": {"size": (48, 40)}}, "height= and width="), ({"render": {"sizes": 4}}, "sizes"),
    ({"sampler": {"rotation_deg": 500}}, "rotation_deg="), ({"length": 0}, "length"),
    ({"render": {"views": -1}}, "views="), ({"render": {"cameras": "nowhere"}}, "nowhere"),
    ({"mode": "sequence", "sampler": {"frames": 0}}, "frames="),
])
def test_bad_options_are_refused_at_construction(kw, match):
    args = {"length": 8, **kw}
    with pytest.raises(ValueError, match=match) as e:
        SynthesizedDataset(**args)
    assert "--" not in str(e.value)


def test_items_carry_side_dofs_and_shape_and_take_a_transform(tmp_path):
    from conftest import run_cli
    out = tmp_path / "run"
    run_cli("generate", "--sample", "prior", "--seed", "4", "--count", "6", "--hand", "both",
            "--shapes", "sample", "--size", "32x24", "--tess", "4", "--backend", "tbb",
            "--mesh", "none", "--quiet", "--out", out)
    drawn = handsynth.sample(6, seed=4, shapes="sample")
    records = handsynth.read_manifest(out)

    def tag(item):
        return dict(item, tagged=torch.tensor(1))

    synthesized = list(SynthesizedDataset(
        6, seed=4, sampler={"shapes": "sample"}, synthesizer={"tess": 4, "hand": "both"},
        render={"height": 24, "width": 32}, transform=tag))
    from_disk = HandDataset(out, transform=tag)
    sides = []
    for i, item in enumerate(synthesized):
        assert int(item["tagged"]) == 1 and int(from_disk[i]["tagged"]) == 1
        _assert_items_equal(item, from_disk[i], half_normals=True)
        assert item["side"].dtype == torch.int64
        assert int(item["side"]) == (records[i].get("side") == "left")
        np.testing.assert_array_equal(item["dofs"].numpy(), drawn["poses"][i])
        np.testing.assert_array_equal(item["shape"].numpy(), drawn["shapes"][i])
        sides.append(int(item["side"]))
    assert 0 < sum(sides) < 6  # both sides among six poses
    mean = next(iter(_synthesized(2)))
    assert torch.equal(mean["shape"], torch.ones(12))  # the mean shape: every factor 1
    with pytest.raises(TypeError, match="transform"):
        HandDataset(out, transform=3)
