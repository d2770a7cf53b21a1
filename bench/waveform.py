#!/usr/bin/python3
"""Waveform iteration against per-step Jacobi (docs/waveform.md): speed and accuracy, measured.

Two tables and a plot, every figure from the runs of this invocation:

1. Every scenario x scheme x transport: steps/s (run.json's steps_per_second: the stepping
   loop only), the end-to-end wall time of the whole `kneecosim run` command (start-up, joining,
   output and plots included), both the median of --repeat runs, the ratio to the in-process
   Jacobi run of the same scenario, and the largest error against `--mode monolithic` of the same
   scenario over every column of trajectory.csv.
2. Convergence (pedaling, the coupled scenario): window 1, 10, 20, 50, 100, 200 x tolerance
   1e-6, 1e-8, 1e-10: iterations per window, exchanges per step, error, steps/s in-process and
   over DDS (median of --convergence-repeat runs).
3. docs/waveform_error_vs_speed.png: error against steps/s for both schemes.

Not a timed test: a measurement for a shared, noisy 2-core machine.

Usage: bench/waveform.py [--kneecosim build/release/app/kneecosim] [--repeat 5]
                         [--convergence-repeat 3] [--markdown bench/WAVEFORM.md]
                         [--plot docs/waveform_error_vs_speed.png]

Every DDS run gets its own domain id (120 + run index modulo 100).
"""

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMES = {"waveform": [], "jacobi": ["--set", "cosim.scheme=jacobi"]}
TRANSPORTS = {
    "inproc": ["--transport", "inproc"],
    "dds udp": ["--transport", "dds", "--dds-transport", "udp"],
    "dds shm": ["--transport", "dds", "--dds-transport", "shm"],
}
WINDOWS = [1, 10, 20, 50, 100, 200]
TOLERANCES = ["1e-6", "1e-8", "1e-10"]

run_index = 0


def run(kneecosim, scenario, arguments, plots=False):
    """One `kneecosim run`: (run.json, rows of trajectory.csv, end-to-end wall time in s)."""
    global run_index
    run_index += 1
    with tempfile.TemporaryDirectory(prefix="kneecosim-bench-") as work:
        out = os.path.join(work, "run")
        command = [kneecosim, "run", os.path.join(REPO, "scenarios", f"{scenario}.toml"), "--out",
                   out, "--domain", str(120 + run_index % 100)] + arguments
        if not plots:
            command.append("--no-plots")
        start = time.monotonic()
        result = subprocess.run(command, capture_output=True, text=True, timeout=600)
        wall = time.monotonic() - start
        if result.returncode != 0:
            sys.exit(f"bench: {' '.join(command)} failed ({result.returncode}):\n{result.stderr}")
        with open(os.path.join(out, "run.json")) as record:
            summary = json.load(record)
        with open(os.path.join(out, "trajectory.csv")) as trajectory:
            rows = [[float(x) for x in row] for row in list(csv.reader(trajectory))[1:]]
        return summary, rows, wall


def largest_error(rows, reference):
    assert len(rows) == len(reference), (len(rows), len(reference))
    return max(abs(a - b) for row, ref in zip(rows, reference) for a, b in zip(row[1:], ref[1:]))


def median_runs(kneecosim, scenario, arguments, repeat, plots=False):
    runs = [run(kneecosim, scenario, arguments, plots) for _ in range(repeat)]
    return (statistics.median(r[0]["steps_per_second"] for r in runs),
            statistics.median(r[2] for r in runs), runs[0][0], runs[0][1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--kneecosim", default=os.path.join(REPO, "build/release/app/kneecosim"))
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--convergence-repeat", type=int, default=3)
    parser.add_argument("--markdown", help="write the tables to this file")
    parser.add_argument("--plot", help="write the error-vs-speed plot to this PNG")
    args = parser.parse_args()

    lines = []

    def emit(line=""):
        print(line, flush=True)
        lines.append(line)

    emit(f"Machine: {os.cpu_count()} CPUs; load average at start "
         f"{os.getloadavg()[0]:.2f}; median of {args.repeat} runs per row.")
    emit()
    emit("| scenario | scheme | transport | steps/s | ratio to inproc Jacobi | end-to-end wall s "
         "(plots included) | iterations per window | exchanges per step | largest error vs "
         "monolithic |")
    emit("|---|---|---|---|---|---|---|---|---|")
    points = {"waveform": [], "jacobi": []}
    for scenario in ["paper", "pedaling"]:
        mono_rate, mono_wall, _, reference = median_runs(
            args.kneecosim, scenario, ["--mode", "monolithic"], args.repeat, plots=True)
        emit(f"| {scenario} | monolithic | inproc | {mono_rate:,.0f} | - | {mono_wall:.2f} | - | - "
             f"| 0 (the reference) |")
        baseline = None
        for scheme in ["jacobi", "waveform"]:
            for transport, transport_args in TRANSPORTS.items():
                rate, wall, summary, rows = median_runs(
                    args.kneecosim, scenario, SCHEMES[scheme] + transport_args, args.repeat,
                    plots=True)
                if baseline is None:
                    baseline = rate
                error = largest_error(rows, reference)
                s = summary["scheme"]
                emit(f"| {scenario} | {scheme} | {transport} | {rate:,.0f} | {rate / baseline:.2f} "
                     f"| {wall:.2f} | {s['iterations_per_window_mean']:.2f} "
                     f"| {s['exchanges_per_step']:.4f} | {error:.2e} |")
                points[scheme].append((rate, error, f"{scenario} {transport}"))
    emit()

    _, _, _, reference = median_runs(args.kneecosim, "pedaling", ["--mode", "monolithic"], 1)
    emit(f"Convergence, pedaling (median of {args.convergence_repeat} runs for steps/s):")
    emit()
    emit("| window (steps) | tolerance | iterations per window (mean / max) | exchanges per step "
         "| largest error vs monolithic | steps/s inproc | steps/s dds udp |")
    emit("|---|---|---|---|---|---|---|")
    for window in WINDOWS:
        for tolerance in TOLERANCES:
            settings = ["--set", f"cosim.window={window}", "--set", f"cosim.tolerance={tolerance}"]
            inproc, _, summary, rows = median_runs(
                args.kneecosim, "pedaling", settings + TRANSPORTS["inproc"],
                args.convergence_repeat)
            dds, _, dds_summary, dds_rows = median_runs(
                args.kneecosim, "pedaling", settings + TRANSPORTS["dds udp"],
                args.convergence_repeat)
            assert dds_rows == rows, "DDS and inproc differ"
            s = summary["scheme"]
            error = largest_error(rows, reference)
            emit(f"| {window} | {tolerance} | {s['iterations_per_window_mean']:.2f} / "
                 f"{s['iterations_per_window_max']} | {s['exchanges_per_step']:.4f} | {error:.2e} "
                 f"| {inproc:,.0f} | {dds:,.0f} |")
            points["waveform"].append((dds, error, f"W={window} tol={tolerance} dds"))
    emit()

    if args.markdown:
        with open(args.markdown, "w") as out:
            out.write("# Waveform iteration against Jacobi: measured (bench/waveform.py)\n\n")
            out.write("\n".join(lines) + "\n")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        figure, axes = plt.subplots(figsize=(8, 5))
        for scheme, marker in (("jacobi", "s"), ("waveform", "o")):
            rates = [p[0] for p in points[scheme]]
            errors = [max(p[1], 1e-16) for p in points[scheme]]
            axes.scatter(rates, errors, marker=marker, label=scheme, alpha=0.8)
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.set_xlabel("steps/s (stepping loop)")
        axes.set_ylabel("largest error vs monolithic (all columns)")
        axes.set_title("kneecosim: error against speed, Jacobi and waveform iteration")
        axes.grid(True, which="both", alpha=0.3)
        axes.legend()
        figure.tight_layout()
        figure.savefig(args.plot, dpi=110)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
