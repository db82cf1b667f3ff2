"""Fork after OpenCL: a process forked after its parent started OpenCL (a DataLoader worker,
os.fork()) never waits forever in PoCL, whose runtime does not survive fork. backend "auto"
runs on oneTBB there (with a RuntimeWarning), "opencl" raises handsynth.Error naming the fix,
"tbb" works; the child exits normally. Each case runs in a subprocess whose timeout (generous:
only there to turn a hang into a failure) is the test's only clock."""

import os
import subprocess
import sys
import textwrap

import pytest

import handsynth

TIMEOUT_S = 300

PRELUDE = """
import os, sys, warnings
import numpy as np
import handsynth

def opencl_parent():
    # The parent uses a Synthesizer on the default back end: OpenCL when it is usable.
    synth = handsynth.Synthesizer(tess=4)
    out = synth.render(handsynth.sample(2, seed=1)["poses"], height=24, width=32)
    if not synth.backend.startswith("opencl"):
        print("NO-OPENCL", synth.notice)
        sys.exit(0)
    return synth, out
"""


def _run(body):
    script = PRELUDE + textwrap.dedent(body)
    try:
        result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"hung (no exit within {TIMEOUT_S} s); stdout: {e.stdout!r}")
    if result.stdout.startswith("NO-OPENCL"):
        if os.environ.get("HANDSYNTH_REQUIRE_OPENCL") == "1":
            pytest.fail(f"OpenCL required but unusable: {result.stdout}")
        pytest.skip(f"no OpenCL in the parent: {result.stdout.strip()}")
    assert result.returncode == 0, result.stdout + result.stderr
    return result


LOADER = """
import torch
from torch.utils.data import DataLoader
from handsynth.torch import SynthesizedDataset
backend, workers = sys.argv[1], int(sys.argv[2])
render = {"height": 24, "width": 32, "cameras": "back,palm"}
data = SynthesizedDataset(12, seed=3, synthesizer={"tess": 4, "backend": backend},
                          render=render, block=1)
parent_synth, _ = opencl_parent()
first = next(iter(data))  # an item taken in the main process (auto, opencl: on OpenCL)
try:
    items = list(DataLoader(data, batch_size=None, num_workers=workers))
except handsynth.Error as e:
    print("ERROR", str(e).replace(chr(10), " "))
    sys.exit(0)
reference = list(SynthesizedDataset(12, seed=3, synthesizer={"tess": 4, "backend": "tbb"},
                                    render=render, block=1))
got = sorted(items, key=lambda it: (int(it["index"]), int(it["view"])))
assert [(int(a["index"]), int(a["view"])) for a in got] == \\
    [(int(b["index"]), int(b["view"])) for b in reference]
for a, b in zip(got, reference):
    assert (a["keypoints_3d"] - b["keypoints_3d"]).abs().max() < 1e-3  # README: back ends agree
    assert torch.equal(a["dofs"], b["dofs"])
print("OK", len(items))
"""


def _loader(backend, workers):
    script = PRELUDE + textwrap.dedent(LOADER)
    try:
        result = subprocess.run([sys.executable, "-c", script, backend, str(workers)],
                                capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"DataLoader hung (no exit within {TIMEOUT_S} s); stdout: {e.stdout!r}")
    if result.stdout.startswith("NO-OPENCL"):
        if os.environ.get("HANDSYNTH_REQUIRE_OPENCL") == "1":
            pytest.fail(f"OpenCL required but unusable: {result.stdout}")
        pytest.skip(f"no OpenCL in the parent: {result.stdout.strip()}")
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


@pytest.mark.skipif(not handsynth.OPENCL_BUILT_IN, reason="built without OpenCL")
@pytest.mark.parametrize("workers", [2, 4])
@pytest.mark.parametrize("backend", ["auto", "tbb", "serial"])
def test_workers_forked_after_opencl_finish_on_tbb(backend, workers):
    assert _loader(backend, workers).startswith("OK 12")


@pytest.mark.skipif(not handsynth.OPENCL_BUILT_IN, reason="built without OpenCL")
@pytest.mark.parametrize("workers", [2, 4])
def test_explicit_opencl_in_a_forked_worker_is_a_clear_error(workers):
    out = _loader("opencl", workers)
    assert out.startswith("ERROR"), out
    assert "forked" in out and 'backend "tbb"' in out and "spawn or forkserver" in out, out
    assert "--" not in out.split("ERROR", 1)[1].split("Original Traceback")[-1]


@pytest.mark.skipif(not handsynth.OPENCL_BUILT_IN, reason="built without OpenCL")
def test_plain_fork_after_opencl():
    out = _run("""
        parent_synth, parent_out = opencl_parent()
        explicit = handsynth.Synthesizer(tess=4, backend="opencl")
        poses = handsynth.sample(2, seed=1)["poses"]
        pid = os.fork()
        if pid == 0:
            try:
                # A new auto Synthesizer runs on oneTBB, saying why.
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    fresh = handsynth.Synthesizer(tess=4)
                assert fresh.backend == "tbb", fresh.backend
                assert "forked" in fresh.notice and any("forked" in str(w.message) for w in caught)
                assert handsynth.opencl_inherited_through_fork()
                out = fresh.render(poses, height=24, width=32)
                assert np.abs(out["keypoints_3d"] - parent_out["keypoints_3d"]).max() < 1e-3
                # The parent's auto Synthesizer, inherited: switches to oneTBB, same numbers.
                with warnings.catch_warnings(record=True):
                    warnings.simplefilter("always")
                    inherited = parent_synth.render(poses, height=24, width=32)
                assert parent_synth.backend == "tbb", parent_synth.backend
                assert np.abs(inherited["depth"][np.isfinite(inherited["depth"])]).max() > 0
                # Explicit OpenCL: an error naming the fix, new or inherited.
                for make in (lambda: handsynth.Synthesizer(tess=4, backend="opencl"),
                             lambda: explicit.meshes(poses)):
                    try:
                        make()
                        raise AssertionError("no error")
                    except handsynth.Error as e:
                        assert 'backend "tbb"' in str(e) and "fork" in str(e), str(e)
                del explicit, parent_synth  # inherited handles: leaked, never released
                # oneTBB on every core in the child.
                handsynth.set_num_threads(0)
                tbb = handsynth.Synthesizer(tess=4, backend="tbb").meshes(poses)
                assert tbb["vertices"].shape[0] == 2
            except BaseException as e:
                print("CHILD FAILED", repr(e), flush=True)
                os._exit(1)
            sys.exit(0)  # a normal exit: atexit handlers and static destructors run
        _, status = os.waitpid(pid, 0)
        assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
        # The parent keeps its OpenCL.
        assert not handsynth.opencl_inherited_through_fork()
        again = explicit.meshes(poses)
        print("OK")
    """)
    assert "OK" in out.stdout, out.stdout + out.stderr


def test_tbb_after_fork_uses_every_core_and_agrees():
    # The parent runs oneTBB on all cores, then forks: the child's oneTBB works (no OpenCL).
    out = _run("""
        handsynth.set_num_threads(0)
        synth = handsynth.Synthesizer(tess=4, backend="tbb")
        poses = handsynth.sample(64, seed=2)["poses"]
        parent = synth.render(poses, height=24, width=32)
        pids = []
        for k in range(2):
            pid = os.fork()
            if pid == 0:
                code = 1
                try:
                    child = synth.render(poses, height=24, width=32)
                    fresh = handsynth.Synthesizer(tess=4, backend="tbb").render(
                        poses, height=24, width=32)
                    same = all(np.array_equal(child[k], parent[k], equal_nan=True) and
                               np.array_equal(fresh[k], parent[k], equal_nan=True)
                               for k in ("depth", "part", "keypoints_2d"))
                    code = 0 if same else 2
                finally:
                    os._exit(code)
            pids.append(pid)
        for pid in pids:
            _, status = os.waitpid(pid, 0)
            assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
        print("OK")
    """)
    assert "OK" in out.stdout
