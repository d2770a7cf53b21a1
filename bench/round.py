#!/usr/bin/python3
"""The distributed run's speed against its limits: monolithic, the wire, and each scheme.

Every figure from the runs of this invocation, taken in turn (--repeat rounds of every row), as
medians and as ratios measured in the same run:

- `--mode monolithic` (the baseline of every ratio) and `--mode reference`;
- waveform iteration and per-step Jacobi, in process and over DDS (udp, and shm with --shm);
- the round breakdown: one more waveform run over DDS with KNEECOSIM_ROUND_TRACE
  (dds/round_trace.h), each participant's medians of a round, its computing, its Write call,
  its waiting, and the delivery and wake-up latency of the waveforms it received;
- the wire's limit: kneecosim-bench-lockstep (bench/dds_limit/lockstep.cpp), four plain Fast DDS
  processes exchanging one small sample per step in lockstep and computing nothing: no per-step
  scheme can be faster on this machine. Jacobi over DDS is shown as a ratio to it.

The host's steal time over the run (the `steal` column of /proc/stat) is printed with it: at
30 % steal a DDS run loses two thirds of its speed, an in-process one barely anything.

Not a timed test: a measurement for a shared, noisy 2-core machine.

Usage: bench/round.py [--build build/release] [--scenario pedaling] [--t-end 10] [--repeat 3]
                      [--limit-steps 10000] [--shm] [--markdown FILE]

Every DDS run gets its own domain id (60 + run index modulo 50).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from proc_stat import cpu_counters

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
run_index = 0


def next_domain():
    global run_index
    run_index += 1
    return str(60 + run_index % 50)


def kneecosim_run(build, scenario, arguments):
    """One `kneecosim run --no-plots`: its run.json."""
    with tempfile.TemporaryDirectory(prefix="kneecosim-round-") as work:
        out = os.path.join(work, "run")
        command = [os.path.join(build, "app", "kneecosim"), "run",
                   os.path.join(REPO, "scenarios", f"{scenario}.toml"), "--out", out,
                   "--no-plots", "--quiet"] + arguments
        result = subprocess.run(command, capture_output=True, text=True, timeout=900)
        if result.returncode != 0:
            sys.exit(f"round: {' '.join(command)} failed ({result.returncode}):\n{result.stderr}")
        with open(os.path.join(out, "run.json")) as record:
            return json.load(record)


def breakdown(build, scenario, t_end):
    """One waveform DDS run with KNEECOSIM_ROUND_TRACE: per role, the medians (us) of a round
    (one publish to the next), its computing, its Write call, the rest (waiting for the others'
    waveforms), and per received waveform the delivery and wake-up latencies."""
    with tempfile.TemporaryDirectory(prefix="kneecosim-trace-") as trace:
        os.environ["KNEECOSIM_ROUND_TRACE"] = trace
        try:
            summary = kneecosim_run(build, scenario,
                                    t_end + ["--dds-transport", "udp", "--domain", next_domain()])
        finally:
            del os.environ["KNEECOSIM_ROUND_TRACE"]
        roles = {}
        for name in sorted(os.listdir(trace)):
            with open(os.path.join(trace, name)) as record:
                data = json.load(record)
            roles[data["role"]] = data
    rounds = summary["scheme"]["iterations_per_window_mean"] * summary["scheme"]["windows"]
    wall_per_round = 1e6 * summary["loop_wall_time_s"] / rounds
    rows = []
    for role in ("left_leg", "right_leg", "crank"):
        data = roles.get(role)
        if data is None:
            sys.exit(f"round: no round trace of {role}")
        med = {key: statistics.median(data[key]) if data[key] else float("nan")
               for key in ("cycle_us", "compute_us", "publish_us", "delivery_us", "wake_us")}
        rows.append((role, med["cycle_us"], med["compute_us"], med["publish_us"],
                     med["cycle_us"] - med["compute_us"] - med["publish_us"], med["delivery_us"],
                     med["wake_us"], len(data["cycle_us"])))
    return wall_per_round, rows


def limit_run(build, steps, transport):
    """The four lockstep processes: the orchestrator's steps/s."""
    program = os.path.join(build, "bench", "kneecosim-bench-lockstep")
    domain = next_domain()
    common = ["--domain", domain, "--steps", str(steps), "--transport", transport, "--timeout",
              "30"]
    orchestrator = subprocess.Popen([program, "--role", "orchestrator"] + common,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    participants = [subprocess.Popen([program, "--role", str(r)] + common,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                    for r in (1, 2, 3)]
    try:
        out, err = orchestrator.communicate(timeout=120)
        for participant in participants:
            participant.communicate(timeout=60)
    finally:
        for process in [orchestrator] + participants:
            if process.poll() is None:
                process.kill()
                process.wait()
    if orchestrator.returncode != 0:
        sys.exit(f"round: the lockstep limit failed ({orchestrator.returncode}): {err}")
    fields = out.split()
    return float(fields[fields.index("steps_per_second") + 1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default=os.path.join(REPO, "build", "release"))
    parser.add_argument("--scenario", default="pedaling")
    parser.add_argument("--t-end", default="10")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--limit-steps", type=int, default=10000)
    parser.add_argument("--shm", action="store_true", help="also the DDS shm transport")
    parser.add_argument("--markdown", help="write the table to this file")
    args = parser.parse_args()

    t_end = ["--set", f"cosim.t_end={args.t_end}"]
    jacobi = ["--set", "cosim.scheme=jacobi"]
    rows = [("monolithic", lambda: kneecosim_run(args.build, args.scenario,
                                                t_end + ["--mode", "monolithic"])),
            ("waveform inproc", lambda: kneecosim_run(args.build, args.scenario,
                                                      t_end + ["--transport", "inproc"])),
            ("waveform dds udp", lambda: kneecosim_run(
                args.build, args.scenario,
                t_end + ["--dds-transport", "udp", "--domain", next_domain()])),
            ("jacobi inproc", lambda: kneecosim_run(args.build, args.scenario,
                                                    t_end + jacobi + ["--transport", "inproc"])),
            ("jacobi dds udp", lambda: kneecosim_run(
                args.build, args.scenario,
                t_end + jacobi + ["--dds-transport", "udp", "--domain", next_domain()]))]
    if args.shm:
        rows.insert(3, ("waveform dds shm", lambda: kneecosim_run(
            args.build, args.scenario,
            t_end + ["--dds-transport", "shm", "--domain", next_domain()])))
        rows.append(("jacobi dds shm", lambda: kneecosim_run(
            args.build, args.scenario,
            t_end + jacobi + ["--dds-transport", "shm", "--domain", next_domain()])))
    limits = [("limit udp", "udp")] + ([("limit shm", "shm")] if args.shm else [])

    _, total_before, steal_before = cpu_counters()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load = os.getloadavg()[0]
    rates = {}
    iterations = {}
    for _ in range(args.repeat):
        for label, call in rows:
            summary = call()
            rates.setdefault(label, []).append(summary["steps_per_second"])
            if "scheme" in summary:
                iterations[label] = summary["scheme"]["iterations_per_window_mean"]
        for label, transport in limits:
            rates.setdefault(label, []).append(limit_run(args.build, args.limit_steps, transport))
    _, total_after, steal_after = cpu_counters()
    steal = 100.0 * (steal_after - steal_before) / max(1, total_after - total_before)

    median = {label: statistics.median(values) for label, values in rates.items()}
    mono = median["monolithic"]
    lines = [f"{args.scenario}, t_end {args.t_end}: {started}, {os.cpu_count()} CPUs, load "
             f"{load:.2f} at start, steal {steal:.1f} % over the run; median of {args.repeat} "
             "(rows taken in turn).", "",
             "| run | steps/s | ratio to monolithic | ratio to the wire's limit (udp) | "
             "iterations per window |", "|---|---|---|---|---|"]
    for label, _ in rows + [(label, None) for label, _ in limits]:
        rate = median[label]
        lines.append(f"| {label} | {rate:,.0f} | {rate / mono:.3f} | "
                     f"{rate / median['limit udp']:.2f} | "
                     f"{iterations.get(label, '-') if label in iterations else '-'} |")
    wall_per_round, trace_rows = breakdown(args.build, args.scenario, t_end)
    lines += ["", f"Round breakdown (waveform over DDS udp, one traced run, "
              f"KNEECOSIM_ROUND_TRACE): {wall_per_round:.0f} us of wall time per round "
              "(loop wall time / rounds); medians in us:", "",
              "| role | round (publish to publish) | computing | Write call | waiting for the "
              "others | delivery (written to taken) | wake-up (notify to running) | rounds |",
              "|---|---|---|---|---|---|---|---|"]
    for role, cycle, compute, publish, rest, delivery, wake, count in trace_rows:
        lines.append(f"| {role} | {cycle:.0f} | {compute:.0f} | {publish:.0f} | {rest:.0f} | "
                     f"{delivery:.0f} | {wake:.0f} | {count} |")
    print("\n".join(lines))
    if args.markdown:
        with open(args.markdown, "w") as out:
            out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
