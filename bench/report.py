#!/usr/bin/python3
"""Benchmark report: OpenCL vs oneTBB per stage, over T, batch size and threads, EXR codecs.

Runs build/handsynth_bench (Google Benchmark 1.7: --benchmark_min_time takes plain seconds) once
per thread count of --threads, with HANDSYNTH_BENCH_THREADS set (PoCL reads its cap once per
process, so one process per count). Every run executes the Stage/ sweep (--stage-filter); only
the all-cores run (count 0 if listed, else the highest count) adds --filter (EXR, end to end, the
old stage benchmarks). The runs are saved together in one JSON file (--json-out) that --json
redraws without running. Draws one PNG and prints Markdown tables to stdout. Absolute rates
drift on a shared machine: compare the ratios. OpenCL / oneTBB comes from one run; the thread
scaling divides rates of two runs (two processes, minutes apart).

    /usr/bin/python3 bench/report.py --threads 1,2 --min-time 0.5 --repetitions 3 --filter \
        'ControlNets|Surfaces/|EndToEnd|WriteOnly|BM_WriteMapsExr/|Parallel64|RasterPosesPresets'
    /usr/bin/python3 bench/report.py --json bench/report.json   # re-plot saved runs
"""
import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CODECS = ["none", "rle", "zips", "zip", "piz"]  # kCodecs in bench/bench_exr.cpp, by index
BACKENDS = {"serial": "serial", "tbb": "oneTBB", "opencl": "OpenCL"}  # name part -> label
COLORS = {"serial": "tab:gray", "tbb": "tab:blue", "opencl": "tab:orange"}
SECONDS = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
# The Stage/ sweep of bench_stages.cpp (stageArgs): T at batch 64, the batch size at T = 8.
STAGES = {"controlnets": "control nets", "surfaces": "surfaces"}
STAGE_NAME = re.compile(r"Stage/(tbb|opencl)/(controlnets|surfaces)/tess:(\d+)/batch:(\d+)")
SWEEPS = {"tess": {"fixed": 64, "symbol": "T", "label": "tessellation T"},
          "batch": {"fixed": 8, "symbol": "B", "label": "batch size B (poses per call, log)"}}
SCALING_BATCHES = (64, 1000)  # the thread-scaling panel, at T = 8
THREAD_STYLES = ["-", "--", ":", "-."]  # per run: all cores first (solid)
THREAD_COLORS = ["tab:green", "tab:purple", "tab:brown", "tab:olive"]


def parse_args():
    """Command-line options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bench", default=str(ROOT / "build" / "handsynth_bench"))
    p.add_argument("--json", help="redraw these saved runs (a --json-out file, or one Google "
                   "Benchmark JSON, taken as the all-cores run) instead of running")
    p.add_argument("--threads", default="1,2",
                   help="comma-separated HANDSYNTH_BENCH_THREADS values, one run each (0: all "
                   "cores); the all-cores run is 0 if listed, else the highest count")
    p.add_argument("--stage-filter", default="^Stage/",
                   help="--benchmark_filter of every run (the T / batch / thread sweep)")
    p.add_argument("--filter", help="added to the stage filter in the all-cores run only "
                   "(unset: that run executes every benchmark)")
    p.add_argument("--min-time", help="seconds, passed as --benchmark_min_time (e.g. 0.05)")
    p.add_argument("--repetitions", type=int, default=1,
                   help="passed as --benchmark_repetitions; medians are used when > 1")
    p.add_argument("--out", default=str(ROOT / "bench" / "report.png"), help="the PNG")
    p.add_argument("--json-out", help="where the runs are saved together (default: --out "
                   "with .json); rewritten after every run")
    args = p.parse_args()
    try:
        args.threads = list(dict.fromkeys(int(t) for t in args.threads.split(",") if t.strip()))
    except ValueError:
        p.error(f"--threads {args.threads!r}: not comma-separated integers")
    if not args.threads or min(args.threads) < 0:
        p.error("--threads needs one or more counts >= 0")
    return args


def all_cores_count(counts):
    """The thread count whose run also executes --filter: 0 (all cores) if listed, else the
    highest."""
    return 0 if 0 in counts else max(counts)


def run_bench(bench, json_path, bench_filter, min_time, repetitions, threads):
    """Run the benchmark binary with HANDSYNTH_BENCH_THREADS=threads, results to json_path; its
    stdout goes to our stderr. Returns the command line (for the saved runs)."""
    cmd = [bench, "--benchmark_format=json", f"--benchmark_out={json_path}"]
    if bench_filter:
        cmd.append(f"--benchmark_filter={bench_filter}")
    if min_time:  # 1.7.1 rejects the 1.8 form "0.05s"
        cmd.append(f"--benchmark_min_time={min_time.rstrip('s')}")
    if repetitions > 1:
        cmd.append(f"--benchmark_repetitions={repetitions}")
    line = f"HANDSYNTH_BENCH_THREADS={threads} {shlex.join(cmd)}"
    print("running:", line, file=sys.stderr)
    env = dict(os.environ, HANDSYNTH_BENCH_THREADS=str(threads))
    code = subprocess.run(cmd, cwd=ROOT, stdout=sys.stderr, env=env).returncode
    if code != 0:
        sys.exit(f"handsynth_bench exited with {code} (HANDSYNTH_BENCH_THREADS={threads})")
    return line


def run_all(args, json_out):
    """One run per thread count, in the order given; after each, all runs so far are saved to
    json_out as {"runs": [{threads, all_cores, filter, command, context, benchmarks}]}."""
    ac = all_cores_count(args.threads)
    runs = []
    with tempfile.TemporaryDirectory(prefix="handsynth_report_") as tmp:
        for threads in args.threads:
            if threads == ac:
                bench_filter = f"{args.stage_filter}|{args.filter}" if args.filter else None
            else:
                bench_filter = args.stage_filter
            path = Path(tmp) / f"threads{threads}.json"
            command = run_bench(args.bench, path, bench_filter, args.min_time,
                                args.repetitions, threads)
            text = path.read_text() if path.exists() else ""
            if not text.strip():
                sys.exit(f"no results with HANDSYNTH_BENCH_THREADS={threads}: "
                         f"did the filter {bench_filter!r} match no benchmark?")
            data = json.loads(text)
            runs.append({"threads": threads, "all_cores": threads == ac, "filter": bench_filter,
                         "command": command, "context": data.get("context", {}),
                         "benchmarks": data.get("benchmarks", [])})
            Path(json_out).write_text(json.dumps({"runs": runs}, indent=1))
    print(f"saved {len(runs)} runs: {json_out}", file=sys.stderr)


def parse_results(benchmarks):
    """({name: entry}, failed) of one run. The name drops the /real_time and /iterations:N
    suffixes; with repetitions the median aggregate replaces the single runs."""
    results, failed = {}, []
    for entry in benchmarks:
        name = re.sub(r"/(real_time|manual_time|iterations:\d+)", "", entry["run_name"])
        if entry.get("error_occurred"):
            failed.append(f"{name}: {entry.get('error_message', 'error')}")
        elif entry.get("run_type") == "aggregate":
            if entry.get("aggregate_name") == "median":
                results[name] = entry
        else:
            results.setdefault(name, entry)
    return results, failed


def load_runs(path):
    """The saved runs, all-cores run first, then by falling thread count: dicts with threads,
    all_cores, results ({name: entry}), stage (stage_rates), context, failed. A plain Google
    Benchmark JSON (one run, the old report) is taken as the all-cores run."""
    text = Path(path).read_text()
    if not text.strip():
        sys.exit(f"{path} is empty: did the filter match no benchmark?")
    data = json.loads(text)
    saved = data["runs"] if "runs" in data else [
        {"threads": 0, "all_cores": True, "context": data.get("context", {}),
         "benchmarks": data.get("benchmarks", [])}]
    runs = []
    for run in saved:
        results, failed = parse_results(run["benchmarks"])
        runs.append({"threads": run["threads"], "all_cores": run["all_cores"],
                     "results": results, "stage": stage_rates(results),
                     "context": run.get("context", {}), "failed": failed})
    runs.sort(key=lambda r: (not r["all_cores"], -(r["threads"] or 1 << 20)))
    return runs


def rate(entry, counter="poses/s"):
    """Throughput of a result: the counter, else items_per_second, else 1 / real time (s)."""
    if entry is None:
        return None
    for key in (counter, "items_per_second"):
        if key in entry:
            return float(entry[key])
    return 1.0 / (entry["real_time"] * SECONDS[entry.get("time_unit", "ns")])


def ratio(a, b):
    """a / b, or None when either is missing."""
    return a / b if a is not None and b else None


def times(q):
    """A ratio as '0.86x', '-' when missing."""
    return f"{q:.2f}x" if q else "-"


def fmt(value):
    """A number with 3 significant digits (k/M prefixes), '-' when missing."""
    if value is None:
        return "-"
    if abs(value) >= 1e6:
        return f"{value / 1e6:.3g} M"
    return f"{value / 1e3:.3g} k" if abs(value) >= 1e3 else f"{value:.3g}"


def collect(results):
    """The data of the panels: stage rows, rates over T and end-to-end cases."""
    stages = []  # (label, {backend: poses/s})
    for family, label in (("ControlNets", "control nets"),
                          ("ControlNetsShaped", "control nets, shaped")):
        stages.append((label, {b: rate(results.get(f"{family}/{b}")) for b in BACKENDS}))
    over_t = {b: {} for b in BACKENDS}  # Surfaces/<backend>/<T>
    for name, entry in results.items():
        m = re.fullmatch(r"Surfaces/(\w+)/(\d+)", name)
        if m and m.group(1) in BACKENDS:
            over_t[m.group(1)][int(m.group(2))] = rate(entry)
    for t in sorted({t for rates in over_t.values() for t in rates}):
        stages.append((f"surfaces T={t}", {b: over_t[b].get(t) for b in BACKENDS}))
    e2e = {}  # (tess, size) -> {backend: entry}, plus "write" for WriteOnly
    for name, entry in results.items():
        m = re.fullmatch(r"(EndToEnd|WriteOnly)/tess:(\d+)/size:(\d+)(?:/opencl:(\d))?", name)
        if m:
            key = "write" if m.group(1) == "WriteOnly" else ("opencl" if m.group(4) == "1" else "tbb")
            e2e.setdefault((int(m.group(2)), int(m.group(3))), {})[key] = entry
    for (t, size), case in sorted(e2e.items()):
        if "tbb" in case and "opencl" in case:
            stages.append((f"end to end T={t} {size}px",
                           {b: rate(case.get(b)) for b in ("tbb", "opencl")}))
    stages = [(label, r) for label, r in stages if any(v is not None for v in r.values())]
    return stages, over_t, e2e


def stage_rates(results):
    """poses/s of the Stage/ sweep of one run: {(backend, stage, T, batch): rate}."""
    rates = {}
    for name, entry in results.items():
        m = STAGE_NAME.fullmatch(name)
        if m:
            rates[(m.group(1), m.group(2), int(m.group(3)), int(m.group(4)))] = rate(entry)
    return rates


def sweep(rates, backend, stage, axis):
    """{x: poses/s} of one back end and stage along axis "tess" (at batch 64) or "batch" (at
    T = 8; batch 64 comes from the T sweep)."""
    fixed = SWEEPS[axis]["fixed"]
    if axis == "tess":
        return {t: r for (b, s, t, n), r in rates.items() if (b, s, n) == (backend, stage, fixed)}
    return {n: r for (b, s, t, n), r in rates.items() if (b, s, t) == (backend, stage, fixed)}


def thread_label(threads):
    """'1 thread', '2 threads', 'all cores' (0)."""
    if threads == 0:
        return "all cores"
    return f"{threads} thread" + ("" if threads == 1 else "s")


def cores_used(threads, cpus):
    """The cores a run can use: its cap (0: all), at most cpus."""
    return min(threads or cpus, cpus)


def scaling_pairs(runs):
    """(run, base) pairs of the thread scaling: every run against the lowest thread count."""
    base = min(runs, key=lambda r: r["threads"] or 1 << 20)
    return [(run, base) for run in runs if run is not base], base


def note(ax, title, text):
    """A panel that only says why it has no data."""
    ax.set_title(title)
    ax.axis("off")
    ax.text(0.5, 0.5, text, ha="center", va="center", wrap=True, fontsize=10,
            bbox={"boxstyle": "round", "fc": "#f4f4f4", "ec": "#999"})


def ratio_bars(ax, rows, title, ylabel, ref, color):
    """Bars of (label, ratio) rows with their values on top and a dashed line at ref."""
    values = [q or 0 for _, q in rows]
    bars = ax.bar(range(len(rows)), values, color=color)
    for bar, (_, q) in zip(bars, rows):
        ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height(),
                times(q), ha="center", va="bottom")
    ax.axhline(ref, color="k", lw=0.8, ls="--")
    ax.set_ylim(0, max(values + [ref]) * 1.25)
    ax.set_xticks(range(len(rows)), [label for label, _ in rows], rotation=20, ha="right")
    ax.set(title=title, ylabel=ylabel)


def plot_stages(ax_rate, ax_ratio, stages):
    """Grouped bars of poses/s per stage and back end, and the OpenCL/oneTBB ratio per stage."""
    if not stages:
        for ax in (ax_rate, ax_ratio):
            note(ax, "Stages", "no ControlNets / Surfaces / EndToEnd pairs in this run")
        return
    labels = [label for label, _ in stages]
    for i, b in enumerate(BACKENDS):
        xs = [j + (i - 1) * 0.27 for j, (_, r) in enumerate(stages) if r.get(b) is not None]
        ys = [r[b] for _, r in stages if r.get(b) is not None]
        ax_rate.bar(xs, ys, width=0.27, color=COLORS[b], label=BACKENDS[b])
    ax_rate.set_yscale("log")
    ax_rate.set_ylabel("poses/s (log)")
    ax_rate.set_title("Rate per stage (1,000 poses/batch; end to end 256 poses)")
    ax_rate.set_xticks(range(len(labels)), labels, rotation=20, ha="right")
    ax_rate.legend()
    ratio_bars(ax_ratio, [(label, ratio(r.get("opencl"), r.get("tbb"))) for label, r in stages],
               "OpenCL / oneTBB per stage (same run; > 1: OpenCL faster)",
               "OpenCL rate / oneTBB rate", 1.0, "tab:orange")


def plot_tess(ax_rate, ax_ratio, over_t, e2e):
    """Surfaces (and end to end at 256 px) over T: poses/s per back end, and the ratios."""
    if not any(over_t.values()):
        for ax in (ax_rate, ax_ratio):
            note(ax, "Over tessellation T", "no Surfaces/<backend>/<T> results in this run")
        return
    for b, rates in over_t.items():
        ts = sorted(rates)
        if ts:
            ax_rate.plot(ts, [rates[t] for t in ts], "o-", color=COLORS[b],
                         label=f"surfaces, {BACKENDS[b]}")
    for b in ("tbb", "opencl"):
        ts = sorted(t for (t, size), case in e2e.items() if size == 256 and b in case)
        if ts:
            ax_rate.plot(ts, [rate(e2e[(t, 256)][b]) for t in ts], "s--", color=COLORS[b],
                         label=f"end to end 256 px, {BACKENDS[b]}")
    all_t = sorted({t for rates in over_t.values() for t in rates} | {t for t, _ in e2e})
    ax_rate.set(yscale="log", xlabel="tessellation T", ylabel="poses/s (log)",
                title="Over tessellation T (batch 1,000; end to end 256 poses)")
    ax_rate.set_xticks(all_t)
    ax_rate.legend(fontsize=8)
    pairs = (("opencl", "tbb", "surfaces, OpenCL / oneTBB"),
             ("tbb", "serial", "surfaces, oneTBB / serial"))
    highest = 1.0
    for num, den, label in pairs:
        ts = [t for t in sorted(over_t[num]) if ratio(over_t[num][t], over_t[den].get(t))]
        qs = [over_t[num][t] / over_t[den][t] for t in ts]
        if ts:  # the values go in the legend: labels at the points would overlap
            values = ", ".join(f"T={t} {times(q)}" for t, q in zip(ts, qs))
            ax_ratio.plot(ts, qs, "o-", label=f"{label}: {values}")
            highest = max([highest] + qs)
    ax_ratio.axhline(1.0, color="k", lw=0.8, ls="--")
    ax_ratio.set(xlabel="tessellation T", ylabel="rate ratio", title="Ratios over T (same run)")
    ax_ratio.set_xticks(all_t)
    ax_ratio.set_ylim(0, highest * 1.5)  # room for the legend
    ax_ratio.legend(fontsize=8, loc="upper left")


def plot_sweep(ax_rate, ax_ratio, runs, stage, axis):
    """One stage along T (batch 64) or the batch size (T = 8): poses/s per back end and thread
    count (colour: back end, line style: thread count), and below it OpenCL / oneTBB per thread
    count with the values in the legend (labels at the points would overlap)."""
    info = SWEEPS[axis]
    fixed = (f"batch {info['fixed']}" if axis == "tess" else f"T={info['fixed']}")
    letter = "a" if axis == "tess" else "b"
    title = f"({letter}) {STAGES[stage]} over {info['symbol']} ({fixed}): poses/s"
    xs_all, highest = set(), 1.0
    for i, run in enumerate(runs):
        style, label = THREAD_STYLES[i % len(THREAD_STYLES)], thread_label(run["threads"])
        curves = {b: sweep(run["stage"], b, stage, axis) for b in ("tbb", "opencl")}
        for b, points in curves.items():
            xs = sorted(points)
            if xs:
                ax_rate.plot(xs, [points[x] for x in xs], marker="o", ls=style, color=COLORS[b],
                             label=f"{BACKENDS[b]}, {label}")
                xs_all.update(xs)
        ocl, tbb = curves["opencl"], curves["tbb"]
        xs = [x for x in sorted(ocl) if ratio(ocl[x], tbb.get(x))]
        qs = [ocl[x] / tbb[x] for x in xs]
        if xs:
            values = ", ".join(f"{x}: {times(q)}" for x, q in zip(xs, qs))
            ax_ratio.plot(xs, qs, marker="o", ls=style, color=THREAD_COLORS[i % len(THREAD_COLORS)],
                          label=f"{label}  ({info['symbol']} {values})")
            highest = max([highest] + qs)
    if not xs_all:
        for ax in (ax_rate, ax_ratio):
            note(ax, title, f"no Stage/<backend>/{stage} results along {info['symbol']}")
        return
    xs_all = sorted(xs_all)
    ax_rate.set(yscale="log", ylabel="poses/s (log)", title=title)
    log_rate_axis(ax_rate)
    ax_rate.legend(fontsize=8, ncol=4, loc="upper center")
    ax_rate.tick_params(labelbottom=False)
    ax_ratio.axhline(1.0, color="k", lw=0.8, ls="--")
    ax_ratio.set(xlabel=info["label"], ylabel="OpenCL / oneTBB\n(>1: OpenCL faster)")
    ax_ratio.set_ylim(0, highest * 1.6)  # room for the legend
    ax_ratio.legend(fontsize=8, loc="upper left", title="OpenCL rate / oneTBB rate, same run",
                    title_fontsize=8)
    for ax in (ax_rate, ax_ratio):
        if axis == "batch":
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks(xs_all, [str(x) for x in xs_all])
        ax.grid(alpha=0.3)


def log_rate_axis(ax):
    """Log y ticks at 1, 2, 5 per decade with k/M labels, and headroom at the top for a
    one-line legend."""
    ax.yaxis.set_major_locator(LogLocator(subs=(1, 2, 5)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: fmt(y)))
    ax.yaxis.set_minor_formatter(NullFormatter())
    low, high = ax.get_ylim()
    ax.set_ylim(low, high * (high / low) ** 0.25)


def grouped_bars(ax, groups, series, refs):
    """Bars of series [(label, colour, [value per group])] side by side per group, the value on
    top of each bar; horizontal lines at refs [(y, label, line style)]."""
    width = 0.8 / max(1, len(series))
    highest = max([y for y, _, _ in refs] + [v or 0 for _, _, values in series for v in values])
    for i, (label, color, values) in enumerate(series):
        xs = [g + (i - (len(series) - 1) / 2) * width for g in range(len(groups))]
        bars = ax.bar(xs, [v or 0 for v in values], width=width * 0.95, color=color, label=label)
        for bar, v in zip(bars, values):
            ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height(), times(v),
                    ha="center", va="bottom", fontsize=8)
    for y, label, style in refs:
        ax.axhline(y, color="k", lw=0.8, ls=style, label=label)
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylim(0, highest * 1.35)
    ax.legend(fontsize=8, loc="upper left", ncol=2)


def scaling_groups(runs):
    """The (stage, T, batch) cases of the thread panels that some run has, with x labels."""
    keys = [(s, SWEEPS["batch"]["fixed"], n) for s in STAGES for n in SCALING_BATCHES]
    have = {k[1:] for run in runs for k in run["stage"]}
    keys = [k for k in keys if k in have]
    return keys, [f"{STAGES[s]}\nT={t}, batch {n}" for s, t, n in keys]


def plot_scaling(ax, runs, cpus):
    """(c) Rate at each thread count / rate at the lowest count, per back end and stage."""
    pairs, base = scaling_pairs(runs)
    keys, groups = scaling_groups(runs)
    more = " or ".join(thread_label(run["threads"]) for run, _ in pairs) or "more threads"
    title = f"(c) Thread scaling: rate at {more} / rate at {thread_label(base['threads'])}"
    if not pairs or not keys:
        note(ax, title, "needs Stage/ results at two or more thread counts (--threads 1,2)")
        return
    series, refs = [], []
    for run, _ in pairs:
        for b in ("tbb", "opencl"):
            series.append((f"{BACKENDS[b]}, {thread_label(run['threads'])} / "
                           f"{thread_label(base['threads'])}",
                           COLORS[b] if len(pairs) == 1 else None,
                           [ratio(run["stage"].get((b, *k)), base["stage"].get((b, *k)))
                            for k in keys]))
        ideal = cores_used(run["threads"], cpus) / cores_used(base["threads"], cpus)
        refs.append((ideal, f"ideal {ideal:g}x ({cpus} CPUs)", "--"))
    refs = list(dict.fromkeys(refs)) + [(1.0, "1: no gain", ":")]
    grouped_bars(ax, groups, series, refs)
    ax.set(title=title, ylabel="rate ratio, separate runs\n(>1: faster with more threads)")


def plot_thread_ratio(ax, runs):
    """(c) OpenCL / oneTBB at each thread count, same cases as plot_scaling."""
    keys, groups = scaling_groups(runs)
    title = "(c) OpenCL / oneTBB at each thread count (each from one run)"
    if not keys:
        note(ax, title, "no Stage/ results at T=8, batch 64 or 1000")
        return
    series = [(thread_label(run["threads"]), THREAD_COLORS[i % len(THREAD_COLORS)],
               [ratio(run["stage"].get(("opencl", *k)), run["stage"].get(("tbb", *k)))
                for k in keys]) for i, run in enumerate(runs)]
    grouped_bars(ax, groups, series, [(1.0, "1: equal", "--")])
    ax.set(title=title, ylabel="OpenCL rate / oneTBB rate\n(>1: OpenCL faster)")


def with_ratio(value, ref):
    """'value (value/ref x)', or just the value when there is no reference."""
    return f"{fmt(value)} ({value / ref:.2f}x)" if value and ref else fmt(value)


def codec_table(results):
    """EXR codec rows: codec, serial us/file, files/s serial and 64 parallel, bytes (vs zip)."""
    zip_serial = rate(results.get("BM_WriteMapsExr/3/0"), "files/s")
    zip_par = rate(results.get("BM_WriteMapsExrParallel64/3"), "files/s")
    zip_bytes = (results.get("BM_WriteMapsExr/3/0") or {}).get("bytes")
    rows = []
    for name in sorted(n for n in results if re.fullmatch(r"BM_WriteMapsExr/\d/\d", n)):
        index, float_n = (int(x) for x in name.split("/")[1:])
        serial = results[name]
        par = None if float_n else results.get(f"BM_WriteMapsExrParallel64/{index}")
        rows.append([CODECS[index] + (", float N" if float_n else ""),
                     f"{serial['real_time'] * SECONDS[serial['time_unit']] * 1e6:.0f}",
                     with_ratio(rate(serial, "files/s"), zip_serial),
                     with_ratio(rate(par, "files/s"), zip_par) if par else "-",
                     with_ratio(serial.get("bytes"), zip_bytes)])
    header = ["codec", "serial us/file", "files/s serial (vs zip)",
              "files/s 64 parallel (vs zip)", "bytes/file (vs zip)"]
    return header, rows


def e2e_table(e2e):
    """End-to-end rows (generate, default codec zip) against the write-only ceiling."""
    rows = []
    for (t, size), case in sorted(e2e.items()):
        write = rate(case.get("write"))
        for b in ("tbb", "opencl"):
            if b in case:
                rows.append([f"T={t}, {size}x{size}, {BACKENDS[b]}", fmt(rate(case[b])),
                             fmt(rate(case[b], "MB/s")), fmt(write),
                             times(ratio(rate(case[b]), write))])
    header = ["case", "poses/s", "output MB/s", "write-only poses/s", "end-to-end / write-only"]
    return header, rows


def draw_table(ax, title, header, rows, max_rows):
    """A matplotlib table from the top of the panel, which is sized for max_rows rows."""
    ax.axis("off")
    ax.set_title(title)
    if not rows:
        ax.text(0.5, 0.5, "no results in this run", ha="center", va="center")
        return
    height = min(1.0, (len(rows) + 1) / (max_rows + 1))
    table = ax.table(cellText=rows, colLabels=header, cellLoc="center",
                     bbox=[0, 1 - height, 1, height])
    table.auto_set_font_size(False)
    table.set_fontsize(11)
    for (r, _), cell in table.get_celld().items():
        if r == 0:
            cell.set_facecolor("#dde6f0")


def markdown(header, rows):
    """A Markdown table (a note when there are no rows)."""
    if not rows:
        return "(no results in this run)"
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])


def stage_table(stages):
    """Stage rows for Markdown: rates and the OpenCL / oneTBB and oneTBB / serial ratios."""
    header = ["stage", "oneTBB poses/s", "OpenCL poses/s", "OpenCL / oneTBB", "oneTBB / serial"]
    rows = [[label, fmt(r.get("tbb")), fmt(r.get("opencl")),
             times(ratio(r.get("opencl"), r.get("tbb"))), times(ratio(r.get("tbb"), r.get("serial")))]
            for label, r in stages]
    return header, rows


def sweep_table(runs, axis):
    """Markdown rows along T or the batch size: the all-cores rates and OpenCL / oneTBB at all
    cores, then the ratio at each other thread count."""
    info, main_run, others = SWEEPS[axis], runs[0], runs[1:]
    header = ["stage", info["symbol"], "oneTBB poses/s", "OpenCL poses/s",
              f"OpenCL / oneTBB ({thread_label(main_run['threads'])})"]
    header += [f"OpenCL / oneTBB ({thread_label(run['threads'])})" for run in others]
    rows = []
    for stage, label in STAGES.items():
        curves = {b: sweep(main_run["stage"], b, stage, axis) for b in ("tbb", "opencl")}
        for x in sorted(set(curves["tbb"]) | set(curves["opencl"])):
            tbb, ocl = curves["tbb"].get(x), curves["opencl"].get(x)
            row = [label, x, fmt(tbb), fmt(ocl), times(ratio(ocl, tbb))]
            for run in others:
                pair = [sweep(run["stage"], b, stage, axis).get(x) for b in ("opencl", "tbb")]
                row.append(times(ratio(*pair)))
            rows.append(row)
    return header, rows


def scaling_table(runs):
    """Markdown rows of the thread scaling: every Stage/ case, rate ratio per back end of each
    run over the lowest thread count."""
    pairs, base = scaling_pairs(runs)
    if not pairs:
        return [], []
    header = ["stage", "T", "batch"] + [
        f"{BACKENDS[b]} {thread_label(run['threads'])} / {thread_label(base['threads'])}"
        for run, _ in pairs for b in ("tbb", "opencl")]
    cases = sorted({k[1:] for run in runs for k in run["stage"]},
                   key=lambda k: (list(STAGES).index(k[0]), k[1], k[2]))
    rows = [[STAGES[s], t, n] + [times(ratio(run["stage"].get((b, s, t, n)),
                                             base["stage"].get((b, s, t, n))))
                                 for run, _ in pairs for b in ("tbb", "opencl")]
            for s, t, n in cases]
    return header, rows


def suptitle(runs, cpus):
    """The figure title: date, CPUs and the load average (1 min) at the start of each run."""
    loads = ", ".join(f"{thread_label(run['threads'])} (load "
                      f"{(run['context'].get('load_avg') or ['?'])[0]:.3g})"
                      if run["context"].get("load_avg") else thread_label(run["threads"])
                      for run in runs)
    return (f"handsynth_bench {runs[0]['context'].get('date', '')}, {cpus} CPUs; runs: {loads}\n"
            "compare ratios, not absolute rates")


def main():
    """Run or load, plot, print."""
    args = parse_args()
    json_path = args.json or args.json_out or str(Path(args.out).with_suffix(".json"))
    if not args.json:
        run_all(args, json_path)
    runs = load_runs(json_path)
    main_run = runs[0]  # all cores: the EXR, end-to-end and old stage benchmarks
    results, context = main_run["results"], main_run["context"]
    stages, over_t, e2e = collect(results)
    cpus = context.get("num_cpus", 1)
    codecs, e2e_rows = codec_table(results), e2e_table(e2e)

    fig = plt.figure(figsize=(16, 38))
    grid = fig.add_gridspec(7, 2, height_ratios=[1.1, 1, 1.45, 1.45, 1, 0.7, 0.45], hspace=0.3)
    plot_stages(fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1]), stages)
    plot_tess(fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1]), over_t, e2e)
    for row, axis in ((2, "tess"), (3, "batch")):
        for col, stage in enumerate(STAGES):
            cell = grid[row, col].subgridspec(2, 1, height_ratios=[1.6, 1], hspace=0.08)
            ax_rate = fig.add_subplot(cell[0])
            plot_sweep(ax_rate, fig.add_subplot(cell[1], sharex=ax_rate), runs, stage, axis)
    plot_scaling(fig.add_subplot(grid[4, 0]), runs, cpus)
    plot_thread_ratio(fig.add_subplot(grid[4, 1]), runs)
    draw_table(fig.add_subplot(grid[5, :]), "EXR codecs, one 256x256 map per file "
               "(BM_WriteMapsExr, BM_WriteMapsExrParallel64)", *codecs, 8)
    draw_table(fig.add_subplot(grid[6, :]), "End to end (EndToEnd, 256 poses, PLY + EXR zip) "
               "vs write-only ceiling (WriteOnly)", *e2e_rows, 5)
    fig.suptitle(suptitle(runs, cpus), fontsize=13, y=0.995)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.96, bottom=0.015)
    fig.savefig(args.out, dpi=90)

    pairs, base = scaling_pairs(runs)
    print(f"## Benchmark ratios ({json_path}, {cpus} CPUs; runs: "
          f"{', '.join(thread_label(run['threads']) for run in runs)})\n")
    print(f"Stages and end to end ({thread_label(main_run['threads'])}, "
          "1,000 poses/batch, end to end 256 poses):\n")
    print(markdown(*stage_table(stages)))
    print(f"\n### OpenCL / oneTBB over T (Stage/, batch {SWEEPS['tess']['fixed']})\n\n"
          + markdown(*sweep_table(runs, "tess")))
    print(f"\n### OpenCL / oneTBB over the batch size (Stage/, T={SWEEPS['batch']['fixed']})\n\n"
          + markdown(*sweep_table(runs, "batch")))
    if pairs:
        print(f"\n### Thread scaling: rate / rate at {thread_label(base['threads'])} "
              f"(separate runs; ideal {cores_used(pairs[0][0]['threads'], cpus)}x on {cpus} CPUs)"
              "\n\n" + markdown(*scaling_table(runs)))
    else:
        print("\nThread scaling: one thread count only (--threads 1,2 for the scaling)")
    print("\n### EXR codecs\n\n" + markdown(*codecs))
    print("\n### End to end vs write-only\n\n" + markdown(*e2e_rows))
    failed = [f"[{thread_label(run['threads'])}] {f}" for run in runs for f in run["failed"]]
    if failed:
        print("\nFailed: " + "; ".join(failed))
    print(f"\nPNG: {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
