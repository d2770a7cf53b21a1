#!/usr/bin/python3
"""The window integrator, measured: accuracy against rtol, speed against monolithic, long rides.

Three parts, every figure from the runs of this invocation (docs/waveform.md explains them):

1. Accuracy: for paper, pedaling and pedaling with crank.kinematics=planar, at rtol 1e-8,
   1e-10, 1e-12 (atol = rtol / 100): the largest state error (q, q' of both knees, theta,
   theta') of the waveform co-simulation and of `--mode monolithic` against `--mode reference`
   (an 8th-order Runge-Kutta at rtol 1e-13), the ratio, and with --plot the plot of both
   against rtol.
2. Speed: pedaling and paper (t_end --speed-t-end, default 60): steps/s of the stepping loop
   (run.json) of monolithic, waveform in-process and waveform over DDS (udp), medians of
   --repeat runs taken in turn, and each as a ratio to monolithic of the same run set; with
   --baseline BIN the same rows for another build (e.g. main before a change), its runs in turn
   with ours.
3. Long rides: paper, pedaling and planar at t_end --long-t-end (default 3600), in-process and
   over DDS: wall time, steps/s, iterations per window, the peak resident memory (VmHWM) of the
   largest process (for DDS the largest of the five: launcher and four), and whether
   both transports gave the same bytes. The same at t_end 60 gives the memory a short ride
   takes: nothing but the CSV may grow with t_end.

Each part prints the host's steal time over it (the `steal` column of /proc/stat): on a shared
VM a DDS run loses most of its speed to it.

Not a timed test: a measurement for a shared, noisy 2-core machine.

Usage: bench/integrator.py [--kneecosim build/release/app/kneecosim] [--repeat 3]
                           [--parts accuracy,speed,long] [--plot docs/waveform_error_vs_rtol.png]
                           [--baseline OTHER_BUILD/app/kneecosim]
                           [--markdown bench/INTEGRATOR.md]

Every DDS run gets its own domain id (140 + run index modulo 90).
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

from proc_stat import cpu_counters

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = {
    "paper": ("paper", []),
    "pedaling": ("pedaling", []),
    "planar": ("pedaling", ["--set", "crank.kinematics=planar"]),
}
RTOLS = ["1e-8", "1e-10", "1e-12"]
STATE_COLUMNS = [1, 2, 4, 5, 7, 8]  # left q, q', right q, q', crank theta, theta'

run_index = 0


class Steal:
    """The share of CPU time the hypervisor took from this VM between start and stop."""

    @staticmethod
    def read():
        _, total, steal = cpu_counters()
        return total, steal

    def __init__(self):
        self.total, self.steal = Steal.read()

    def percent(self):
        total, steal = Steal.read()
        return 100.0 * (steal - self.steal) / max(1, total - self.total)


def descendants(pid):
    """pid and every process below it (from /proc/PID/task/*/children)."""
    found, pending = [], [pid]
    while pending:
        current = pending.pop()
        found.append(current)
        try:
            for task in os.listdir(f"/proc/{current}/task"):
                with open(f"/proc/{current}/task/{task}/children") as children:
                    pending.extend(int(c) for c in children.read().split())
        except OSError:
            pass  # it ended meanwhile
    return found


def peak_rss_mib(pid):
    """VmHWM of a process in MiB (0 if it ended)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def waited(command):
    """Runs command to its end: (exit status, stderr, wall s, the largest peak resident memory of
    it and the processes it starts, in MiB). The peaks (VmHWM) are read every 0.1 s while the
    processes live (getrusage cannot tell: a child forked from this Python process carries its
    resident memory across exec)."""
    start = time.monotonic()
    with tempfile.TemporaryFile(mode="w+") as errors:
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=errors, text=True)
        peaks = {}
        while True:
            for pid in descendants(child.pid):
                peaks[pid] = max(peaks.get(pid, 0.0), peak_rss_mib(pid))
            try:
                child.wait(timeout=0.1)
                break
            except subprocess.TimeoutExpired:
                pass
        errors.seek(0)
        stderr = errors.read()
    return child.returncode, stderr, time.monotonic() - start, max(peaks.values(), default=0.0)


def run(kneecosim, case, arguments, keep_rows=False, plot=False):
    """One `kneecosim run` without plots: (run.json, rows or None, wall s, peak RSS in MiB); with
    plot, also the wall s and peak RSS of drawing its trajectory.png (kneecosim-plot)."""
    global run_index
    run_index += 1
    scenario, extra = CASES[case]
    with tempfile.TemporaryDirectory(prefix="kneecosim-bench-") as work:
        out = os.path.join(work, "run")
        command = [kneecosim, "run", os.path.join(REPO, "scenarios", f"{scenario}.toml"), "--out",
                   out, "--no-plots", "--domain", str(140 + run_index % 90)] + extra + arguments
        status, stderr, wall, rss = waited(command)
        if status != 0:
            sys.exit(f"bench: {' '.join(command)} failed ({status}):\n{stderr}")
        with open(os.path.join(out, "run.json")) as record:
            summary = json.load(record)
        rows = None
        if keep_rows:
            with open(os.path.join(out, "trajectory.csv")) as trajectory:
                rows = [[float(x) for x in row] for row in list(csv.reader(trajectory))[1:]]
        if plot:
            plotter = os.path.join(os.path.dirname(kneecosim), "kneecosim-plot")
            status, stderr, plot_wall, plot_rss = waited(
                [plotter, "--csv", os.path.join(out, "trajectory.csv"), "--out",
                 os.path.join(out, "trajectory.png"), "--crank"])
            if status != 0:
                sys.exit(f"bench: kneecosim-plot failed ({status}):\n{stderr}")
            return summary, rows, wall, rss, plot_wall, plot_rss
        return summary, rows, wall, rss


def largest_state_error(rows, reference):
    assert len(rows) == len(reference), (len(rows), len(reference))
    return max(abs(row[j] - ref[j]) for row, ref in zip(rows, reference) for j in STATE_COLUMNS)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--kneecosim", default=os.path.join(REPO, "build/release/app/kneecosim"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--parts", default="accuracy,speed,long")
    parser.add_argument("--speed-t-end", default="60")
    parser.add_argument("--baseline", help="another kneecosim binary (an earlier build) whose "
                        "speed rows are measured in the same run, its runs in turn with ours")
    parser.add_argument("--long-t-end", default="3600")
    parser.add_argument("--plot", help="write the error-vs-rtol plot to this PNG")
    parser.add_argument("--markdown", help="write the tables to this file")
    args = parser.parse_args()
    parts = args.parts.split(",")
    lines = []

    def emit(line=""):
        print(line, flush=True)
        lines.append(line)

    emit(f"Machine: {os.cpu_count()} CPUs; load average at start {os.getloadavg()[0]:.2f}; "
         f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
    emit()

    errors = {}
    if "accuracy" in parts:
        steal = Steal()
        emit("Accuracy: largest state error against `--mode reference` (atol = rtol / 100).")
        emit()
        emit("| scenario | rtol | waveform | monolithic | waveform / monolithic | iterations per "
             "window |")
        emit("|---|---|---|---|---|---|")
        for case in CASES:
            _, reference, _, _ = run(args.kneecosim, case, ["--mode", "reference"], True)
            for rtol in RTOLS:
                tolerances = ["--set", f"cosim.rtol={rtol}", "--set",
                              f"cosim.atol={float(rtol) / 100:g}"]
                summary, rows, _, _ = run(args.kneecosim, case,
                                          tolerances + ["--transport", "inproc"], True)
                _, mono_rows, _, _ = run(args.kneecosim, case,
                                         tolerances + ["--mode", "monolithic"], True)
                cosim = largest_state_error(rows, reference)
                mono = largest_state_error(mono_rows, reference)
                errors.setdefault(case, []).append((float(rtol), cosim, mono))
                emit(f"| {case} | {rtol} | {cosim:.2e} | {mono:.2e} | {cosim / mono:.2f} | "
                     f"{summary['scheme']['iterations_per_window_mean']:.2f} |")
        emit()
        emit(f"Steal time over the accuracy runs: {steal.percent():.1f} %.")
        emit()

    if "speed" in parts:
        steal = Steal()
        binaries = [("this build", args.kneecosim)]
        if args.baseline:
            binaries.append(("baseline", args.baseline))
        emit(f"Speed: steps/s of the stepping loop, t_end {args.speed_t_end}, median of "
             f"{args.repeat} (every binary's runs taken in turn), ratio to monolithic of the "
             "same binary and runs.")
        if args.baseline:
            emit(f"Baseline: {args.baseline}.")
        emit()
        emit("| scenario | binary | monolithic | waveform inproc | ratio | waveform dds udp | ratio "
             "| iterations per window |")
        emit("|---|---|---|---|---|---|---|---|")
        t_end = ["--set", f"cosim.t_end={args.speed_t_end}"]
        for case in ["pedaling", "planar", "paper"]:
            rates = {}
            iterations = {}
            for _ in range(args.repeat):
                for name, binary in binaries:
                    for label, arguments in (("mono", ["--mode", "monolithic"]),
                                             ("inproc", ["--transport", "inproc"]),
                                             ("dds", ["--transport", "dds", "--dds-transport",
                                                      "udp"])):
                        summary, _, _, _ = run(binary, case, t_end + arguments)
                        rates.setdefault((name, label), []).append(summary["steps_per_second"])
                        if label == "inproc":
                            iterations[name] = summary["scheme"]["iterations_per_window_mean"]
            for name, _ in binaries:
                mono, inproc, dds = (statistics.median(rates[(name, k)])
                                     for k in ("mono", "inproc", "dds"))
                emit(f"| {case} | {name} | {mono:,.0f} | {inproc:,.0f} | {inproc / mono:.2f} | "
                     f"{dds:,.0f} | {dds / mono:.2f} | {iterations[name]:.2f} |")
        emit()
        emit(f"Steal time over the speed runs: {steal.percent():.1f} %.")
        emit()

    if "long" in parts:
        steal = Steal()
        emit(f"Long rides: t_end {args.long_t_end} s (and 60 s for the memory of a short ride).")
        emit()
        emit("| scenario | transport | wall s | steps/s | iterations per window (mean / max) | "
             "peak RSS MiB (largest process) | peak RSS at t_end 60 | same bytes as inproc | "
             "trajectory.png: wall s, peak RSS MiB |")
        emit("|---|---|---|---|---|---|---|---|---|")
        for case in CASES:
            sha = None
            for transport in ("inproc", "dds"):
                arguments = ["--transport", transport]
                _, _, _, short_rss = run(args.kneecosim, case,
                                         arguments + ["--set", "cosim.t_end=60"])
                long_arguments = arguments + ["--set", f"cosim.t_end={args.long_t_end}"]
                plotted = "-"
                if transport == "inproc":
                    summary, _, wall, rss, plot_wall, plot_rss = run(args.kneecosim, case,
                                                                     long_arguments, plot=True)
                    plotted = f"{plot_wall:.1f} s, {plot_rss:.1f}"
                else:
                    summary, _, wall, rss = run(args.kneecosim, case, long_arguments)
                scheme = summary["scheme"]
                same = "-" if sha is None else ("yes" if summary["trajectory_sha256"] == sha
                                                else "NO")
                sha = sha or summary["trajectory_sha256"]
                emit(f"| {case} | {transport} | {wall:.1f} | {summary['steps_per_second']:,.0f} | "
                     f"{scheme['iterations_per_window_mean']:.2f} / "
                     f"{scheme['iterations_per_window_max']} | {rss:.1f} | {short_rss:.1f} | "
                     f"{same} | {plotted} |")
        emit()
        emit(f"Steal time over the long rides: {steal.percent():.1f} %.")
        emit()

    if args.markdown:
        with open(args.markdown, "w") as out:
            out.write("# The window integrator: measured (bench/integrator.py)\n\n")
            out.write("\n".join(lines) + "\n")
    if args.plot and errors:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        figure, axes = plt.subplots(figsize=(8, 5))
        for (case, points), colour in zip(errors.items(), ("tab:blue", "tab:orange", "tab:green")):
            rtols = [p[0] for p in points]
            axes.plot(rtols, [p[1] for p in points], "o-", color=colour,
                      label=f"{case}: waveform co-simulation")
            axes.plot(rtols, [p[2] for p in points], "s--", color=colour, alpha=0.6,
                      label=f"{case}: monolithic (CVODE)")
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.invert_xaxis()
        axes.set_xlabel("cosim.rtol (atol = rtol / 100), tighter to the right")
        axes.set_ylabel("largest state error against the reference")
        axes.set_title("kneecosim: the error follows the integrator's tolerance")
        axes.grid(True, which="both", alpha=0.3)
        axes.legend(fontsize=8)
        figure.tight_layout()
        figure.savefig(args.plot, dpi=110)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
