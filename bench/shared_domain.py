#!/usr/bin/python3
"""Runs that share a DDS domain: what they cost each other.

Two measurements, each for this build and (with --baseline) another build in the same
invocation, so that the figures are ratios measured side by side on this shared machine:

- idle: N runs (default 8) of pedaling over DDS on one domain, all joined and barely stepping
  (`--pace 0.0001`, a step every 10 s), and the share of the machine's cores they keep busy over
  --seconds (from /proc/stat: busy jiffies of all cores over all jiffies, the machine's idle
  share before the runs subtracted);
- concurrent: one unpaced run alone (its steps/s), then M runs (default 4) at once on one
  domain, each one's steps/s as a ratio to the run alone.

Prints the host's steal time over each measurement (the `steal` column of /proc/stat).
Not a timed test: a measurement for a shared, noisy 2-core machine.

Usage: bench/shared_domain.py [--build build/release] [--baseline OTHER_BUILD] [--idle-runs 8]
                              [--seconds 10] [--concurrent 4] [--t-end 10] [--markdown FILE]
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from proc_stat import cpu_counters

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
domain_index = 0


def next_domain():
    global domain_index
    domain_index += 1
    return str(10 + domain_index % 40)


def busy_share(seconds):
    """Share of all cores busy over `seconds`, and the steal share."""
    busy0, total0, steal0 = cpu_counters()
    time.sleep(seconds)
    busy1, total1, steal1 = cpu_counters()
    total = max(1, total1 - total0)
    return (busy1 - busy0) / total, (steal1 - steal0) / total


def start_run(build, work, name, domain, extra):
    out = os.path.join(work, name)
    log = open(os.path.join(work, name + ".log"), "w")
    command = [os.path.join(build, "app", "kneecosim"), "run",
               os.path.join(REPO, "scenarios", "pedaling.toml"), "--transport", "dds",
               "--domain", domain, "--no-plots", "--join-timeout", "60", "--out", out] + extra
    process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                               start_new_session=True)
    return process, out, log.name


def wait_for_text(path, text, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with open(path) as log:
            if text in log.read():
                return True
        time.sleep(0.1)
    return False


def stop(processes):
    for process in processes:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGTERM)
    deadline = time.monotonic() + 20
    for process in processes:
        try:
            process.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def idle(build, runs, seconds):
    """Busy share of the cores with `runs` idle runs on one domain (machine's own subtracted)."""
    before, _ = busy_share(min(5.0, seconds))
    domain = next_domain()
    processes = []
    with tempfile.TemporaryDirectory(prefix="kneecosim-shared-") as work:
        try:
            for i in range(runs):
                process, _, log = start_run(build, work, f"idle-{i}", domain,
                                            ["--pace", "0.0001", "--set", "cosim.t_end=10"])
                processes.append(process)
                if not wait_for_text(log, "all joined and matched", 60):
                    sys.exit(f"shared_domain: idle run {i} did not join:\n{open(log).read()}")
            time.sleep(2)  # discovery settles (announcements, endpoint matching)
            busy, steal = busy_share(seconds)
        finally:
            stop(processes)
    return max(0.0, busy - before), steal, before


def steps_per_second(out):
    with open(os.path.join(out, "run.json")) as record:
        return json.load(record)["steps_per_second"]


def concurrent(build, count, t_end):
    """steps/s of a run alone, and of each of `count` at once on one domain."""
    with tempfile.TemporaryDirectory(prefix="kneecosim-shared-") as work:
        process, out, log = start_run(build, work, "alone", next_domain(),
                                      ["--set", f"cosim.t_end={t_end}"])
        if process.wait(900) != 0:
            sys.exit(f"shared_domain: the run alone failed:\n{open(log).read()}")
        alone = steps_per_second(out)
        busy0, total0, steal0 = cpu_counters()
        domain = next_domain()
        started = [start_run(build, work, f"together-{i}", domain,
                             ["--set", f"cosim.t_end={t_end}"]) for i in range(count)]
        rates, failures = [], []
        for process, out, log in started:
            if process.wait(900) != 0:
                with open(log) as text:
                    failures.append(text.read().strip().splitlines()[-1])
                continue
            rates.append(steps_per_second(out))
        for failure in failures:
            print(f"shared_domain: a concurrent run failed: {failure}", file=sys.stderr)
        _, total1, steal1 = cpu_counters()
    return alone, rates, len(failures), (steal1 - steal0) / max(1, total1 - total0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default=os.path.join(REPO, "build", "release"))
    parser.add_argument("--baseline", help="another build, measured the same way in this run")
    parser.add_argument("--idle-runs", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--concurrent", type=int, default=4)
    parser.add_argument("--t-end", type=float, default=10.0)
    parser.add_argument("--markdown", help="also write the table to this file")
    args = parser.parse_args()
    builds = [("this build", args.build)] + ([("baseline", args.baseline)] if args.baseline else [])
    lines = [f"shared_domain: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
             f"load {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores", "",
             f"| build | {args.idle_runs} idle runs: cores busy | steal | "
             f"run alone steps/s | each of {args.concurrent} at once, ratio to alone "
             f"(min / median) | steal |", "|---|---|---|---|---|---|"]
    for name, build in builds:
        busy, idle_steal, before = idle(build, args.idle_runs, args.seconds)
        alone, rates, failed, steal = concurrent(build, args.concurrent, args.t_end)
        ratios = sorted(rate / alone for rate in rates)
        shown = (f"{ratios[0]:.2f} / {ratios[len(ratios) // 2]:.2f}" if ratios else "-") + (
            f" ({failed} of {args.concurrent} aborted)" if failed else "")
        lines.append(f"| {name} (`{build}`) | {100 * busy:.1f} % (machine before: "
                     f"{100 * before:.1f} %) | {100 * idle_steal:.1f} % | {alone:,.0f} | "
                     f"{shown} | {100 * steal:.1f} % |")
        print(lines[-1], flush=True)
    print("\n".join(lines))
    if args.markdown:
        with open(args.markdown, "w") as out:
            out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
