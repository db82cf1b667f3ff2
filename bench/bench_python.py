#!/usr/bin/python3
"""The Python front end's figures, each measured in one run on a quiet machine:

1. latency: one pose through Synthesizer.meshes and .render (T = 8, 256 x 256, one view)
   per call from Python, next to the per-pose time of a 64-pose batch, per back end;
2. the GIL: R renders on one Python thread vs R renders on each of two threads, with oneTBB
   capped at one thread per call: about 1x the time when the GIL is released, 2x when held;
3. data loading: samples/s from SynthesizedDataset through a DataLoader with 0, 1 and 2
   workers next to HandDataset reading the same samples from a directory generate wrote.

Prints Markdown tables (docs/python.md). Run with the build's module:
    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py --cli build/handsynth
"""

import argparse
import os
import statistics
import subprocess
import tempfile
import threading
import time

import numpy as np
import torch
from torch.utils.data import DataLoader

import handsynth
from handsynth.torch import HandDataset, SynthesizedDataset


def median_time(fn, repeats):
    """Median wall time of fn() over `repeats` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def latency(backends, repeats):
    print("### Latency per pose (T = 8; render: 256 x 256, one view, camera `back`)\n")
    print("| back end | meshes, 1 pose per call | meshes, 64 per call (per pose) "
          "| render, 1 pose per call | render, 64 per call (per pose) |")
    print("|---|---|---|---|---|")
    one = handsynth.sample(1, seed=1)["poses"]
    batch = handsynth.sample(64, seed=1)["poses"]
    for backend in backends:
        try:
            synth = handsynth.Synthesizer(tess=8, backend=backend)
        except handsynth.Error as e:
            print(f"| {backend} | not available: {e} | | | |")
            continue
        m1 = median_time(lambda: synth.meshes(one), repeats)
        m64 = median_time(lambda: synth.meshes(batch), max(5, repeats // 20)) / 64
        r1 = median_time(lambda: synth.render(one), repeats)
        r64 = median_time(lambda: synth.render(batch), max(5, repeats // 20)) / 64
        print(f"| {synth.backend} | {m1 * 1e3:.3f} ms | {m64 * 1e3:.3f} ms "
              f"| {r1 * 1e3:.3f} ms | {r64 * 1e3:.3f} ms |")
    print()


def gil(repeats):
    """Two threads, each with its own Synthesizer, oneTBB capped at one thread."""
    handsynth.set_num_threads(1)
    poses = handsynth.sample(16, seed=2)["poses"]
    synths = [handsynth.Synthesizer(tess=8, backend="tbb") for _ in range(2)]
    for s in synths:
        s.render(poses)

    def work(s):
        for _ in range(repeats):
            s.render(poses)

    t0 = time.perf_counter()
    work(synths[0])
    one = time.perf_counter() - t0
    threads = [threading.Thread(target=work, args=(s,)) for s in synths]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    two = time.perf_counter() - t0
    handsynth.set_num_threads(0)
    print("### The GIL is released: renders of 16 poses (T = 8, 256 x 256), oneTBB capped at "
          "1 thread per call\n")
    print("| threads | renders | wall time | time / one thread's |")
    print("|---|---|---|---|")
    print(f"| 1 | {repeats} | {one:.2f} s | 1.00 |")
    print(f"| 2 | {2 * repeats} | {two:.2f} s | {two / one:.2f} |")
    print()


def data_loading(cli, samples, size, workers_list):
    common = {"tess": 8, "backend": "tbb"}
    render = {"views": 1, "camera_seed": 3, "fit": 0.8, "size": (size, size)}
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        subprocess.run([cli, "generate", "--sample", "prior", "--seed", "7", "--count",
                        str(samples), "--views", "1", "--camera-seed", "3", "--fit", "0.8",
                        "--size", f"{size}x{size}", "--tess", "8", "--mesh", "none",
                        "--backend", "tbb", "--quiet", "--out", out], check=True)
        rows = []
        for workers in workers_list:
            synthesized = SynthesizedDataset(samples, seed=7, synthesizer=common, render=render,
                                             block=32)
            rate_s = loader_rate(synthesized, workers)
            rate_d = loader_rate(HandDataset(out), workers)
            rows.append((workers, rate_s, rate_d))
    print(f"### Samples per second through a DataLoader (batch 32; {size} x {size} depth, "
          f"normals, parts, keypoints; {samples} samples)\n")
    print("| workers | SynthesizedDataset (on the fly) | HandDataset (from disk, EXR) "
          "| on the fly / disk |")
    print("|---|---|---|---|")
    for workers, rate_s, rate_d in rows:
        print(f"| {workers} | {rate_s:.0f} | {rate_d:.0f} | {rate_s / rate_d:.2f} |")
    print()


def loader_rate(dataset, workers):
    """Samples per second of one pass (worker start-up included)."""
    loader = DataLoader(dataset, batch_size=32, num_workers=workers,
                        shuffle=False if isinstance(dataset, HandDataset) else None)
    t0 = time.perf_counter()
    n = sum(batch["depth"].shape[0] for batch in loader)
    return n / (time.perf_counter() - t0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cli", default="build/handsynth")
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--samples", type=int, default=512)
    parser.add_argument("--size", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"handsynth {handsynth.__version__}, {os.cpu_count()} cores, numpy {np.__version__}, "
          f"torch {torch.__version__}\n")
    data_loading(os.path.abspath(args.cli), args.samples, args.size, (0, 1, 2))
    latency(["tbb", "opencl"] if handsynth.OPENCL_BUILT_IN else ["tbb"], args.repeats)
    gil(max(4, args.repeats // 2))


if __name__ == "__main__":
    main()
