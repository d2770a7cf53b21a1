#!/usr/bin/python3
"""Participant restarts and checkpoints (docs/faults.md): what a kill costs, what a checkpoint costs.

Two tables, every figure from the runs of this invocation:

1. Kill to stepping again, per role: one long paced pedaling run over DDS per role
   (--set cosim.t_end=60 --pace 2 --restarts 20, domains 171..173) in which the role's current
   process is killed with SIGKILL --kills times (the first found with pgrep as the launcher's
   child, each later one from the orchestrator's "ROLE replaced by HOST pid P" line; the next
   kill once that line is there and the run has stepped --rows-between-kills rows further).
   From run.json "restarts": kill -> detected_unix_s (the lease), detected -> rolled_back_unix_s
   (seconds_lost: the replacement joins, every participant rolls back), kill ->
   rolled_back_unix_s (the whole outage), steps lost (last_row_before - rolled_back_to_step):
   median and max. Each run must complete byte-identical to the same scenario in-process.
2. What a checkpoint costs: pedaling (waveform) steps/s, run.json's steps_per_second (the
   stepping loop), in-process and over DDS (udp), the median of --repeat runs, for restart
   points made rare (--set cosim.checkpoint_every=1000000: the baseline), the default (a restart
   point every window, the checkpoint file written at most every second) and
   --checkpoint-interval 0 (the file at every restart point); the ratio to the baseline. The
   configurations take turns run by run, so that a change in the machine's load hits them alike.

Not a timed test: a measurement for a shared, noisy 2-core machine.

Usage: bench/restart.py [--kneecosim build/release/app/kneecosim] [--kills 10] [--repeat 5]
                        [--markdown bench/RESTART.md]

DDS domains: 171..173 for table 1, 174..179 for table 2.
"""

import argparse
import datetime
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(REPO, "scenarios", "pedaling.toml")
ROLES = ["left-leg", "right-leg", "crank"]
KILL_RUN = ["--set", "cosim.t_end=60", "--pace", "2", "--restarts", "20"]
CONFIGS = {
    "baseline (cosim.checkpoint_every=1000000)": ["--set", "cosim.checkpoint_every=1000000"],
    "default (every window, file every 1 s)": [],
    "--checkpoint-interval 0 (file every window)": ["--checkpoint-interval", "0"],
}
TRANSPORTS = {
    "inproc": ["--transport", "inproc"],
    "dds udp": ["--transport", "dds", "--dds-transport", "udp"],
}


def fail(message):
    sys.exit(f"bench: {message}")


def reference(kneecosim, work, arguments):
    """trajectory.csv bytes of the scenario run in-process with `arguments`."""
    out = os.path.join(work, f"inproc-{len(os.listdir(work))}")
    command = [kneecosim, "run", SCENARIO, "--transport", "inproc", "--no-plots", "--out", out]
    result = subprocess.run(command + arguments, capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        fail(f"{' '.join(command + arguments)} failed ({result.returncode}):\n{result.stderr}")
    with open(os.path.join(out, "trajectory.csv"), "rb") as trajectory:
        return trajectory.read()


class Rows:
    """Counts the lines of a growing file without reading it again from the start."""

    def __init__(self, path):
        self.path, self.offset, self.count = path, 0, 0

    def __call__(self):
        try:
            with open(self.path, "rb") as f:
                f.seek(self.offset)
                chunk = f.read()
        except FileNotFoundError:
            return self.count
        self.offset += len(chunk)
        self.count += chunk.count(b"\n")
        return self.count


def wait_until(predicate, seconds, what, process=None):
    """Polls `predicate` every 10 ms for up to `seconds`; fails on timeout or if `process` ends."""
    deadline = time.monotonic() + seconds
    while True:
        value = predicate()
        if value:
            return value
        if process is not None and process.poll() is not None:
            fail(f"the run ended ({process.returncode}) while waiting for {what}")
        if time.monotonic() > deadline:
            fail(f"waited {seconds} s for {what}")
        time.sleep(0.01)


def kill_run(kneecosim, work, role, domain, kills, rows_between):
    """One paced DDS run in which `role` is killed `kills` times: (kill times by pid, run.json)."""
    bin_dir = os.path.dirname(os.path.abspath(kneecosim))
    out = os.path.join(work, f"kills-{role}")
    log_path = out + ".log"
    command = [kneecosim, "run", SCENARIO, "--transport", "dds", "--domain", str(domain),
               "--no-plots", "--out", out] + KILL_RUN
    with open(log_path, "w") as log:
        launcher = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    try:
        rows = Rows(os.path.join(out, "trajectory.csv.partial"))
        executable = os.path.join(bin_dir, f"kneecosim-{role}")

        def first_pid():
            found = subprocess.run(["pgrep", "-P", str(launcher.pid), "-f",
                                    f"^{re.escape(executable)}( |$)"],
                                   capture_output=True, text=True).stdout.split()
            return int(found[0]) if found else None

        pid = wait_until(first_pid, 20, f"kneecosim-{role}", launcher)
        replaced = re.compile(rf"{role.replace('-', '_')} replaced by \S+ pid (\d+)")
        killed = {}  # pid -> kill time (unix s)
        for k in range(kills):
            # Stepping, and --rows-between-kills rows past the last rollback.
            target = rows() + rows_between
            wait_until(lambda: rows() >= target, 60, f"row {target} before kill {k + 1}", launcher)
            os.kill(pid, signal.SIGKILL)
            killed[pid] = time.time()

            def replacement():
                with open(log_path) as log:
                    found = replaced.findall(log.read())
                return int(found[k]) if len(found) > k else None

            pid = wait_until(replacement, 30, f"'replaced by' after kill {k + 1}", launcher)
        launcher.wait(timeout=180)
    finally:
        if launcher.poll() is None:
            subprocess.run(["pkill", "-9", "-P", str(launcher.pid)])
            launcher.kill()
            launcher.wait()
    if launcher.returncode != 0:
        with open(log_path) as log:
            fail(f"{' '.join(command)} failed ({launcher.returncode}):\n{log.read()[-3000:]}")
    with open(os.path.join(out, "run.json")) as record:
        summary = json.load(record)
    with open(os.path.join(out, "trajectory.csv"), "rb") as trajectory:
        summary["_trajectory"] = trajectory.read()
    return killed, summary


def steps_per_second(kneecosim, work, arguments, domain):
    out = tempfile.mkdtemp(prefix="run-", dir=work)
    os.rmdir(out)
    command = [kneecosim, "run", SCENARIO, "--no-plots", "--out", out, "--domain",
               str(domain)] + arguments
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        fail(f"{' '.join(command)} failed ({result.returncode}):\n{result.stderr}")
    with open(os.path.join(out, "run.json")) as record:
        summary = json.load(record)
    return summary["steps_per_second"], summary["checkpoints"]


def median_max(values, digits):
    return f"{statistics.median(values):.{digits}f} / {max(values):.{digits}f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--kneecosim", default=os.path.join(REPO, "build/release/app/kneecosim"))
    parser.add_argument("--kills", type=int, default=10, help="kills per role")
    parser.add_argument("--rows-between-kills", type=int, default=250)
    parser.add_argument("--repeat", type=int, default=5, help="runs per row of table 2")
    parser.add_argument("--markdown", help="write the tables to this file")
    args = parser.parse_args()
    started = time.monotonic()

    lines = []

    def emit(line=""):
        print(line, flush=True)
        lines.append(line)

    emit(f"Date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}. Machine: "
         f"{os.cpu_count()} CPUs, shared (other jobs may run); load average at start "
         f"{os.getloadavg()[0]:.2f}.")
    emit()
    with tempfile.TemporaryDirectory(prefix="kneecosim-bench-restart-") as work:
        emit(f"1. Kill to stepping again: `kneecosim run scenarios/pedaling.toml --transport dds "
             f"--domain 171..173 --no-plots {' '.join(KILL_RUN)}`, {args.kills} x `kill -9` of the "
             f"role's current process per run (the next one once the run stepped "
             f"{args.rows_between_kills} rows past the rollback); times in seconds from run.json "
             f"\"restarts\", median / max.")
        emit()
        emit("| role | kills | kill -> detected (lease) | detected -> stepping again "
             "(seconds_lost) | kill -> stepping again | steps lost | run wall s | "
             "byte-identical to inproc |")
        emit("|---|---|---|---|---|---|---|---|")
        expected = reference(args.kneecosim, work, ["--set", "cosim.t_end=60"])
        for index, role in enumerate(ROLES):
            killed, summary = kill_run(args.kneecosim, work, role, 171 + index, args.kills,
                                       args.rows_between_kills)
            restarts = summary.get("restarts", [])
            if len(restarts) != args.kills:
                fail(f"{role}: {len(restarts)} restarts in run.json after {args.kills} kills")
            detect, lost, outage, steps = [], [], [], []
            for entry in restarts:
                if entry["role"] != role.replace("-", "_") or entry["pid_before"] not in killed:
                    fail(f"{role}: a restart nobody asked for: {entry}")
                kill_time = killed[entry["pid_before"]]
                detect.append(entry["detected_unix_s"] - kill_time)
                lost.append(entry["seconds_lost"])
                outage.append(entry["rolled_back_unix_s"] - kill_time)
                steps.append(entry["last_row_before"] - entry["rolled_back_to_step"])
            same = summary["_trajectory"] == expected
            emit(f"| {role} | {len(restarts)} | {median_max(detect, 2)} | {median_max(lost, 2)} "
                 f"| {median_max(outage, 2)} | {median_max(steps, 0)} "
                 f"| {summary['wall_time_s']:.1f} | {'yes' if same else 'NO'} |")
            if not same:
                fail(f"{role}: trajectory.csv differs from the in-process run")
        emit()

        emit(f"2. What a checkpoint costs: `kneecosim run scenarios/pedaling.toml --no-plots` "
             f"(waveform, 10,000 steps) steps/s from run.json, median of {args.repeat} runs (min "
             f"- max), the configurations taking turns; DDS on domains 174..179.")
        emit()
        emit("| transport | configuration | steps/s median | min - max | ratio to baseline | "
             "checkpoint files written | write s |")
        emit("|---|---|---|---|---|---|---|")
        dds_runs = 0
        for transport, transport_args in TRANSPORTS.items():
            results = {name: [] for name in CONFIGS}
            for _ in range(args.repeat):
                for name, config_args in CONFIGS.items():
                    domain = 174 + dds_runs % 6
                    if transport != "inproc":
                        dds_runs += 1
                    results[name].append(steps_per_second(
                        args.kneecosim, work, transport_args + config_args, domain))
            baseline = statistics.median(rate for rate, _ in results[next(iter(CONFIGS))])
            for name, runs in results.items():
                rates = [rate for rate, _ in runs]
                rate = statistics.median(rates)
                written = statistics.median(c["written"] for _, c in runs)
                write_s = statistics.median(c["write_seconds"] for _, c in runs)
                emit(f"| {transport} | {name} | {rate:,.0f} | {min(rates):,.0f} - "
                     f"{max(rates):,.0f} | {rate / baseline:.3f} | {written:g} | {write_s:.4f} |")
        emit()
    emit(f"Load average at the end {os.getloadavg()[0]:.2f}; the whole benchmark took "
         f"{time.monotonic() - started:.0f} s.")

    if args.markdown:
        with open(args.markdown, "w") as out:
            out.write("# Participant restarts and checkpoints: measured (bench/restart.py)\n\n")
            out.write("Command: `/usr/bin/python3 bench/restart.py --markdown bench/RESTART.md` "
                      "(build/release).\n\n")
            out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
