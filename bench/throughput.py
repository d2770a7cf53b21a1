#!/usr/bin/env python3
"""Throughput of kneecosim's stepping loop: steps per second for the monolithic reference, the
in-process co-simulation and the four-process DDS co-simulation (each --dds-transport), on the
paper and pedaling scenarios. Not a timed test: a measurement, printed as a table (median of
--repeat runs, with the ratio to inproc measured in the same invocation) and, with --markdown,
written as bench/RESULTS.md together with a description of the machine.

Usage: bench/throughput.py [--kneecosim build/release/app/kneecosim] [--repeat 5]
                           [--markdown bench/RESULTS.md]

The figure is run.json's steps_per_second: steps / wall time of the stepping loop only (joining,
output and plots excluded). Every DDS run gets its own domain id (150 + run index, 150..232)
so that nothing else on the domain disturbs it.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

SCENARIOS = ["paper", "pedaling"]
# (label, extra arguments of `kneecosim run`)
MODES = [
    ("monolithic", ["--mode", "monolithic", "--transport", "inproc"]),
    ("inproc", ["--transport", "inproc"]),
    ("dds default", ["--transport", "dds", "--dds-transport", "default"]),
    ("dds shm", ["--transport", "dds", "--dds-transport", "shm"]),
    ("dds udp", ["--transport", "dds", "--dds-transport", "udp"]),
]


def machine_description():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    memory = "unknown"
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemTotal"):
                    memory = f"{int(line.split()[1]) / 1024 / 1024:.1f} GiB"
                    break
    except OSError:
        pass
    return (f"{os.cpu_count()} logical CPUs ({cpu}), {memory} RAM, "
            f"{platform.system()} {platform.release()}, Python {platform.python_version()}")


def run_once(kneecosim, repo, scenario, arguments, out, domain):
    command = [kneecosim, "run", os.path.join(repo, "scenarios", f"{scenario}.toml"), "--out",
               out, "--no-plots", "--domain", str(domain)] + arguments
    result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            timeout=120)
    if result.returncode != 0:
        sys.exit(f"bench: `{' '.join(command)}` failed ({result.returncode}):\n{result.stderr}")
    with open(os.path.join(out, "run.json")) as run_json:
        record = json.load(run_json)
    return record["steps_per_second"], record["trajectory_sha256"]


def main():
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kneecosim", default=os.path.join(repo, "build/release/app/kneecosim"))
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--markdown", help="write the table and the machine to this file")
    options = parser.parse_args()

    results = {}
    hashes = {}
    run_index = 0
    with tempfile.TemporaryDirectory(prefix="kneecosim-bench-") as work:
        for scenario in SCENARIOS:
            for label, arguments in MODES:
                rates = []
                for repeat in range(options.repeat):
                    out = os.path.join(work, f"{scenario}-{label.replace(' ', '-')}-{repeat}")
                    rate, sha = run_once(options.kneecosim, repo, scenario, arguments, out,
                                         150 + run_index % 83)
                    run_index += 1
                    rates.append(rate)
                    if label != "monolithic":
                        hashes.setdefault(scenario, set()).add(sha)
                    print(f"  {scenario:9} {label:12} run {repeat + 1}: {rate:9.0f} steps/s",
                          file=sys.stderr)
                results[(scenario, label)] = rates

    lines = ["| scenario | mode | steps/s (median) | min - max | ratio to inproc | x real time |",
             "|---|---|---:|---:|---:|---:|"]
    for scenario in SCENARIOS:
        inproc = statistics.median(results[(scenario, "inproc")])
        for label, _ in MODES:
            rates = results[(scenario, label)]
            median = statistics.median(rates)
            # h = 1 ms in both scenarios: steps/s / 1000 is the speed relative to real time.
            lines.append(f"| {scenario} | {label} | {median:,.0f} | {min(rates):,.0f} - "
                         f"{max(rates):,.0f} | {median / inproc:.3f} | {median / 1000:.1f} |")
    table = "\n".join(lines)
    print(table)
    for scenario, shas in sorted(hashes.items()):
        verdict = "identical" if len(shas) == 1 else "DIFFERENT"
        print(f"{scenario}: trajectory.csv {verdict} over every co-simulation run: "
              f"{', '.join(sorted(shas))}")
    if options.markdown:
        with open(options.markdown, "w") as markdown:
            markdown.write("# Throughput of the stepping loop\n\n")
            markdown.write(f"Machine: {machine_description()}.\n\n")
            markdown.write(f"`bench/throughput.py --repeat {options.repeat}`: median of "
                           f"{options.repeat} runs each, 10 s simulated at h = 1 ms "
                           "(10,000 steps); steps/s of the stepping loop only (run.json "
                           "`steps_per_second`). DDS = four processes (orchestrator, left leg, "
                           "right leg, crank) on this host.\n\n")
            markdown.write(table + "\n\n")
            for scenario, shas in sorted(hashes.items()):
                markdown.write(f"- {scenario}: every co-simulation run (inproc and each DDS "
                               f"transport) wrote the same trajectory.csv, SHA-256 "
                               f"`{', '.join(sorted(shas))}`\n")
    return 0 if all(len(shas) == 1 for shas in hashes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
