#!/usr/bin/env python3
"""Every option of every command refuses bad values the same way (issue 19, items 1-2).

The commands and their options are read from the executables' own --help, so an option added
later is covered without touching this file:
  - every `kneecosim` command (from `kneecosim help`, nested ones such as `security init` too)
    and kneecosim-orchestrator, kneecosim-left-leg, kneecosim-right-leg, kneecosim-crank;
  - a numeric option must carry one of the project's checks (process/dds_cli.h: NUMBER>B,
    NUMBER>=B, NUMBER>B<=H, WHOLE>=L, WHOLE:L..H); a plain INT or FLOAT fails this test;
  - an option with a fixed set of values must carry CHOICE:a|b; any other option taking text
    must be listed in TEXT_OPTIONS below (so a number in disguise cannot slip through);
  - each numeric option gets NaN, infinities, overflow, garbage, an empty value and values just
    out of its range; each choice gets a value not in it. Every one must exit 2 with exactly one
    line on stderr of the form "PROGRAM [COMMAND]: --option VALUE: what is wrong; expected what
    is valid", nothing on stdout, and nothing written (each case runs in an empty folder).
Then the messages of item 2, one case each (the same checks, with the text each must say).

Usage: options_test.py BIN_DIR SOURCE_DIR
"""

import os
import re
import subprocess
import sys
import tempfile

bin_dir, src = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
kneecosim = os.path.join(bin_dir, "kneecosim")
paper = os.path.join(src, "scenarios", "paper.toml")
sweep = os.path.join(src, "scenarios", "sweep_fig8_a.toml")

# Options that take free text (paths, ids, names, addresses), per program/command. An option
# that takes a value and is neither checked as a number or choice nor listed here fails.
TEXT_OPTIONS = {
    "--set", "--out", "--run-id", "--security", "--discovery-server", "--bind", "--web-dir",
    "--security-identity", "--plot",
}

# A command line on which each command's options are tried (its required arguments).
BASES = {
    "kneecosim run": ["run", paper, "--out", "out"],
    "kneecosim resume": ["resume", "nothing-here"],
    "kneecosim figures": ["figures", "--out", "out"],
    "kneecosim topics": ["topics"],
    "kneecosim echo": ["echo", "kneecosim/left_leg/state"],
    "kneecosim hz": ["hz", "kneecosim/left_leg/state"],
    "kneecosim record": ["record", "--out", "out"],
    "kneecosim animate": ["animate", "nothing-here"],
    "kneecosim dashboard": ["dashboard", "--port", "0"],
    "kneecosim security init": ["security", "init", "out"],
    "kneecosim scenarios": ["scenarios"],
    "kneecosim compare": ["compare", "a", "b"],
    "kneecosim help": ["help"],
    "kneecosim-orchestrator": [paper, "--out", "out"],
    "kneecosim-left-leg": [],
    "kneecosim-right-leg": [],
    "kneecosim-crank": [],
}

passed = 0
failures = []


def check(name, ok, detail=""):
    global passed
    if ok:
        passed += 1
    else:
        failures.append(f"{name}: {detail}")
        print(f"FAILED: {name}: {detail}")


def run(program, args, timeout=30):
    """Runs in an empty folder; returns (status, stdout, stderr, files left in the folder)."""
    with tempfile.TemporaryDirectory() as folder:
        try:
            done = subprocess.run([program] + args, cwd=folder, capture_output=True, text=True,
                                  timeout=timeout, stdin=subprocess.DEVNULL)
            status, out, err = done.returncode, done.stdout, done.stderr
        except subprocess.TimeoutExpired as expired:
            status, out, err = "timeout", expired.stdout or "", expired.stderr or ""
        left = sorted(os.listdir(folder))
    return status, out, err, left


def help_text(program, words):
    done = subprocess.run([program] + words + ["--help"], capture_output=True, text=True,
                          timeout=30)
    return done.stdout


def commands():
    """(name, program, words) for every command: nested kneecosim commands and the others."""
    found = []

    def walk(words):
        text = help_text(kneecosim, words)
        subs = []
        if "Subcommands:" in text:
            for line in text.split("Subcommands:", 1)[1].splitlines():
                m = re.match(r"^  (\w[\w-]*)\s", line)
                if m:
                    subs.append(m.group(1))
        if words and not subs:
            found.append((" ".join(["kneecosim"] + words), kneecosim, words))
        for sub in subs:
            if sub != "help" or not words:
                walk(words + [sub])

    walk([])
    found.append(("kneecosim help", kneecosim, ["help"]))
    for name in ["kneecosim-orchestrator", "kneecosim-left-leg", "kneecosim-right-leg",
                 "kneecosim-crank"]:
        found.append((name, os.path.join(bin_dir, name), []))
    return found


def options(program, words):
    """(option, type) for every option of the command that takes a value."""
    text = help_text(program, words)
    section = text.split("Options:", 1)[1] if "Options:" in text else ""
    section = section.split("Subcommands:", 1)[0]
    result = []
    for line in section.splitlines():
        m = re.match(r"^  (?:-\w,)?(--[\w-]+)(?:,-\w)?(?: ([A-Z][^ ]*))?", line)
        if m and m.group(2) and m.group(2) not in ("Print", "Skip"):
            result.append((m.group(1), m.group(2)))
    return result


def bad_values(option_type):
    """The values the option must refuse, or None if the type is not one of the project's."""
    if "CHOICE:" in option_type:
        return ["bogus", "", "NaN"]
    m = re.search(r"NUMBER(>=?)([-\d.e+]+)(?:<=([-\d.e+]+))?$", option_type)
    if m:
        low, high = float(m.group(2)), m.group(3)
        values = ["nan", "NaN", "inf", "-inf", "1e999", "abc", "", "1x", "0x"]
        values.append(f"{low:g}" if m.group(1) == ">" else f"{low - 1:g}")
        values.append(f"{low - 1:g}")
        if high:
            values.append(f"{float(high) * 10:g}")
        return values
    m = re.search(r"WHOLE(?:>=(-?\d+)|:(-?\d+)\.\.(-?\d+))$", option_type)
    if m:
        low = int(m.group(1) if m.group(1) is not None else m.group(2))
        values = ["nan", "inf", "-inf", "abc", "", "1.5", "1e3", "99999999999999999999",
                  str(low - 1)]
        if m.group(3) is not None:
            values.append(str(int(m.group(3)) + 1))
        return values
    return None


REASON = r"(not a number|not finite|out of range|not a whole number|not a choice)"

for name, program, words in commands():
    check(f"{name}: has a base command line in this test", name in BASES,
          "add the command's required arguments to BASES")
    if name not in BASES:
        continue
    base = BASES[name]
    for option, option_type in options(program, words):
        if option_type.startswith("TEXT") and not re.search(r"CHOICE:|NUMBER|WHOLE", option_type):
            check(f"{name} {option}: free text is listed", option in TEXT_OPTIONS,
                  f"type {option_type}: give it a check (process/dds_cli.h) or list it in "
                  "TEXT_OPTIONS")
            continue
        values = bad_values(option_type)
        check(f"{name} {option}: checked by the project's validator", values is not None,
              f"type {option_type}: use NumberAbove, WholeNumberIn or OneOf (process/dds_cli.h)")
        if values is None:
            continue
        for value in values:
            case = f"{name} {option} '{value}'"
            status, out, err, left = run(program, base + [option + "=" + value]
                                         if value.startswith("-") else base + [option, value])
            lines = err.splitlines()
            shown = re.escape(value if value else "''")
            check(f"{case}: exit 2", status == 2, f"exit {status}: {err.strip()[:300]}")
            check(f"{case}: one line on stderr", len(lines) == 1, repr(err[:300]))
            check(f"{case}: nothing on stdout", out == "", repr(out[:200]))
            check(f"{case}: nothing written", left == [], repr(left))
            pattern = rf"^{re.escape(name.split()[0])}[\w -]*: {re.escape(option)} {shown}: " \
                      rf"{REASON}; expected .+"
            check(f"{case}: 'option value: what is wrong; expected what is valid'",
                  len(lines) == 1 and re.match(pattern, lines[0]) is not None, repr(err[:300]))

# Item 2: the messages that sent the user the wrong way, and what they say now.
with tempfile.TemporaryDirectory() as scratch:
    existing = os.path.join(scratch, "existing")
    os.mkdir(existing)
    not_a_run = os.path.join(scratch, "not_a_run")
    os.mkdir(not_a_run)
    run_json = os.path.join(scratch, "run.json")
    open(run_json, "w").write("{}\n")
    cases = [
        (["run", paper, "--out", "/proc/nope"], "not writable"),
        (["run", paper, "--set", "foo=1"], "'foo=1' is not table.key=value; expected e.g."),
        (["run", paper, "--pace", "0"], "--pace 0: out of range; expected a finite number > 0"),
        (["run", sweep, "--jobs", "0"], "--jobs 0: out of range; expected a whole number from 1"),
        (["dashboard", "--plot-every", "nan"], "--plot-every nan: not a whole number"),
        (["figures", "--out", existing], "the folder already exists; kneecosim never writes over "
                                         "an earlier run: choose a new folder"),
        (["resume", not_a_run], "not a run folder"),
        (["resume", run_json], "a file, not a run folder"),
        (["resume", not_a_run, "--set", "cosim.max_iterations=60"],
         "a resumed run keeps the scenario it started with"),
        (["help", "bogus"], "kneecosim help: unknown command 'bogus'"),
        (["security"], "kneecosim security: a command is required: init"),
        (["run", sweep, "--set", "sweep.values=[]"], "sweep.values = []: an empty sweep"),
        (["run", paper, "unexpected"], "kneecosim run: unexpected argument(s) unexpected"),
        (["run", paper, "--jobs"], "kneecosim run: --jobs: needs a value"),
        # Item 4: options that mean nothing for the run are refused, not ignored.
        (["run", paper, "--transport", "inproc", "--security", existing],
         "--security: a DDS option, but this run is --transport inproc"),
        (["run", paper, "--transport", "inproc", "--restarts", "2"], "--restarts: a DDS option"),
        (["run", paper, "--jobs", "2"], "--jobs 2: runs the points of a sweep"),
        (["run", paper, "--mode", "monolithic", "--join-timeout", "3"],
         "--join-timeout: a DDS option"),
        (["run", paper, "--mode", "monolithic", "--set", "cosim.scheme=jacobi"],
         "--set cosim.scheme=jacobi: a key of the co-simulation scheme"),
        (["run", paper, "--mode", "monolithic", "--pace", "1"], "--pace: co-simulation only"),
        (["figures", "--out", "f5", "--t-end", "1e308", "--points", "5"],
         "--t-end 1e308: out of range"),
    ]
    for args, expected in cases:
        case = "kneecosim " + " ".join(a.replace(scratch, "TMP") for a in args)
        status, out, err, left = run(kneecosim, args)
        check(f"{case}: exit 2", status == 2, f"exit {status}: {err.strip()[:300]}")
        check(f"{case}: one line", len(err.splitlines()) == 1, repr(err[:400]))
        check(f"{case}: says '{expected}'", expected in err, repr(err[:400]))
        check(f"{case}: nothing written", left == [], repr(left))
        if args[:2] == ["figures", "--out"]:
            check(f"{case}: no advice to leave --out away (it is required)",
                  "leave --out away" not in err, repr(err[:300]))
    check("figures --out EXISTING: the folder is untouched", os.listdir(existing) == [])

# --domain and --dds-transport without DDS: said once to be ignored, and the run goes on.
status, out, err, left = run(kneecosim, ["run", paper, "--mode", "monolithic", "--domain", "3",
                                         "--no-plots", "--out", "mono"])
check("--mode monolithic --domain 3: runs", status == 0, f"exit {status}: {err[:300]}")
check("--mode monolithic --domain 3: says once it is ignored",
      err.count("kneecosim: note: --domain ignored: this run is --mode monolithic") == 1, err[:300])

# `help`: the program's name in the usage, `help` in the command list, a command's own help.
status, out, err, _ = run(kneecosim, ["help"])
check("kneecosim help: exit 0", status == 0, str(status))
check("kneecosim help: 'Usage: kneecosim'", "Usage: kneecosim [OPTIONS]" in out, out[:200])
check("kneecosim help: lists help", re.search(r"^  help\s", out, re.M) is not None, out[-600:])
status, out, err, _ = run(kneecosim, ["help", "run"])
check("kneecosim help run: exit 0 and 'Usage: kneecosim run'",
      status == 0 and "Usage: kneecosim run [OPTIONS]" in out, out[:200])
status, out, err, _ = run(kneecosim, ["help", "security", "init"])
check("kneecosim help security init", status == 0 and "kneecosim security init" in out,
      out[:200])

print(f"options: {passed} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
