#!/usr/bin/python3
"""Plots for kneecosim, the knee extension-flexion co-simulation of bicycle riding.

Run with Debian's interpreter (``/usr/bin/python3``), which has matplotlib; the
plots are drawn with the non-interactive Agg backend, so no display is needed.

Subcommands
-----------
single --csv PATH --out PNG [--title TEXT] [--crank]
    One run, laid out like the paper's Fig. 6: a 2x2 grid with the left knee's
    angle q(t) and angular velocity q'(t) on the first row and the right knee's
    on the second.  With --crank a third row shows the crank angle theta(t) and
    crank speed omega(t).

sweep --out PNG --figure {fig6,fig7,fig8} --key KEY --run VALUE=CSVPATH
      [--run VALUE=CSVPATH ...] [--title TEXT]
    An overlay of a parameter sweep, one line per run, labelled "KEY = VALUE"
    and coloured with the sequential viridis colormap in order of VALUE
    (numeric order when every VALUE is a number, command-line order otherwise).
    fig6 (muscle length change x = 1..4) is the 2x2 grid of q and q' of both
    knees; fig7 (inertia J) and fig8 (friction a) are 1x2 grids of the angular
    velocity q'(t) of the left and the right knee, as in the paper's Figs. 7-8.

animate --csv PATH --run-json PATH --out FILE --format {mp4,gif}
    The stick-figure animation of a finished run at real time (frame i shows
    t = i / fps; mp4 30 fps, gif 20 fps), knee angles and crank angle written
    on each frame; the planar leg geometry when run.json's crank.kinematics is
    "planar", a schematic for the cosine map.  Encoded by ffmpeg through
    matplotlib's FFMpegWriter into a temporary file renamed once complete.

serve --fd FD
    Draws figures on request (kneecosim starts one such process per run or
    sweep, before the stepping, so that Python and matplotlib load meanwhile):
    each line read from the socket FD is a JSON array of the arguments of one
    of the other subcommands, answered by a line ``ok`` or ``failed``.

analytic --dir DIR
    The closed-form muscle excitation fields.  Reads kink.csv, soliton.csv and
    kink_soliton.csv from DIR (header ``t,x,value``, long format, rows in any
    order, one row per grid point) and writes fig2_kink_antikink.png,
    fig3_soliton_antisoliton.png and fig4_kink_soliton.png into DIR: each a
    pair of 3D surfaces, the field as given (prime mover) on the left and its
    negative (antagonist) on the right.

Trajectory input is the ``trajectory.csv`` of a kneecosim run, with a header
line naming at least the columns

    t,left_q,left_qdot,left_torque,right_q,right_qdot,right_torque,crank_theta,crank_omega

(columns are found by name; extra columns are ignored).  Angles are in rad,
angular rates in rad/s and t in s.

Every PNG is drawn at 150 dpi into a temporary file in its destination folder
and renamed into place once complete, so a failure never leaves a truncated
PNG, and nothing else is created.  Bad input (a missing or unreadable file, a
missing column, a malformed row, no data) makes the script print one line

    kneecosim_plot: <file>: <what is wrong>

on stderr and exit with status 2, before any output is written.  All inputs of
a subcommand are read and checked before the first plot is drawn.
"""

import argparse
import csv
import io
import json
import os
import socket
import sys
import tempfile
import traceback
import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.patches  # noqa: E402

from matplotlib import colormaps  # noqa: E402  (after the backend is chosen)
from matplotlib.figure import Figure  # noqa: E402
import mpl_toolkits.mplot3d  # noqa: E402,F401  (registers the "3d" projection)
import numpy as np  # noqa: E402

PROG = "kneecosim_plot"
DPI = 150
EXIT_BAD_INPUT = 2
SURFACE_T, SURFACE_X = 200, 80  # most facets drawn along t and x of a 3D surface

TRAJECTORY_COLUMNS = (
    "t",
    "left_q",
    "left_qdot",
    "left_torque",
    "right_q",
    "right_qdot",
    "right_torque",
    "crank_theta",
    "crank_omega",
)
GRID_COLUMNS = ("t", "x", "value")

LEFT_TITLE = "Left knee (quadriceps extension)"
RIGHT_TITLE = "Right knee (hamstrings flexion)"
TIME_LABEL = "t (s)"
ANGLE_LABEL = r"angle $q$ (rad)"
VELOCITY_LABEL = r"angular velocity $\dot{q}$ (rad/s)"

# The knee panels of each figure, in row-major order: (column, panel title, y label).
# fig6 is also the layout of `single`.
KNEE_PANELS = {
    "fig6": (
        ("left_q", LEFT_TITLE, ANGLE_LABEL),
        ("left_qdot", LEFT_TITLE, VELOCITY_LABEL),
        ("right_q", RIGHT_TITLE, ANGLE_LABEL),
        ("right_qdot", RIGHT_TITLE, VELOCITY_LABEL),
    ),
    "fig7": (
        ("left_qdot", LEFT_TITLE, VELOCITY_LABEL),
        ("right_qdot", RIGHT_TITLE, VELOCITY_LABEL),
    ),
    "fig8": (
        ("left_qdot", LEFT_TITLE, VELOCITY_LABEL),
        ("right_qdot", RIGHT_TITLE, VELOCITY_LABEL),
    ),
}
SWEEP_GRID = {"fig6": (2, 2), "fig7": (1, 2), "fig8": (1, 2)}
SWEEP_DEFAULT_TITLE = {
    "fig6": "Knee angles and angular velocities, {key} sweep (cf. paper Fig. 6)",
    "fig7": "Knee angular velocities, {key} sweep (cf. paper Fig. 7, inertia J)",
    "fig8": "Knee angular velocities, {key} sweep (cf. paper Fig. 8, friction a)",
}

# The analytic figures: (input CSV, output PNG, figure title, left title, right title).
ANALYTIC_FIGURES = (
    (
        "kink.csv",
        "fig2_kink_antikink.png",
        "Sine-Gordon kink-antikink (cf. paper Fig. 2; antikink shown as -u)",
        "Kink: prime mover excitation",
        "Antikink: antagonist inhibition (-u)",
    ),
    (
        "soliton.csv",
        "fig3_soliton_antisoliton.png",
        "KdV soliton-antisoliton (cf. paper Fig. 3; antisoliton shown as -u)",
        "Soliton: prime mover contraction",
        "Antisoliton: antagonist inhibition (-u)",
    ),
    (
        "kink_soliton.csv",
        "fig4_kink_soliton.png",
        "Kink-soliton coupling (cf. paper Fig. 4; antagonist shown as -u)",
        "Prime mover excitation-contraction",
        "Antagonist inhibition-relaxation (-u)",
    ),
)


class InputError(Exception):
    """Bad input: reported as one line ``kneecosim_plot: <file>: <message>``."""

    def __init__(self, file, message):
        super().__init__(f"{file}: {message}")
        self.file = file
        self.message = message


# --------------------------------------------------------------------------- input


def read_columns(path, required):
    """Reads a CSV file with a header line; returns {column: float array} for `required`.

    Columns are looked up by name in the header; every data row must have as many
    fields as the header and every required field must be a number.  Blank lines
    are skipped.  Raises InputError on any problem.

    A well-formed file (kneecosim's own) is read by numpy in one go; anything else
    falls back to the row-by-row reader, which names the bad line.
    """
    fast = read_columns_fast(path, required)
    if fast is not None:
        return fast
    try:
        with open(path, newline="") as stream:
            rows = list(csv.reader(stream))
    except OSError as error:
        raise InputError(path, error.strerror or str(error)) from None
    except (csv.Error, UnicodeDecodeError) as error:
        raise InputError(path, f"not a readable CSV file ({error})") from None

    numbered = [(number, row) for number, row in enumerate(rows, start=1) if any(f.strip() for f in row)]
    if not numbered:
        raise InputError(path, "empty file (no header line)")
    _, header = numbered[0]
    header = [name.strip() for name in header]
    missing = [name for name in required if name not in header]
    if missing:
        noun = "column" if len(missing) == 1 else "columns"
        raise InputError(path, f"missing {noun} {', '.join(missing)} (header: {','.join(header)})")
    data = numbered[1:]
    if not data:
        raise InputError(path, "no data rows after the header")

    index = {name: header.index(name) for name in required}
    values = {name: np.empty(len(data)) for name in required}
    for row_number, (line, row) in enumerate(data):
        if len(row) != len(header):
            raise InputError(path, f"line {line}: {len(row)} fields, the header has {len(header)}")
        for name, column in index.items():
            try:
                values[name][row_number] = float(row[column])
            except ValueError:
                raise InputError(path, f"line {line}: {name} is not a number: {row[column]!r}") from None
    return values


def read_columns_fast(path, required):
    """numpy's reader for a well-formed CSV: {column: array}, or None to fall back."""
    try:
        with open(path, newline="") as stream:
            header = [name.strip() for name in stream.readline().rstrip("\r\n").split(",")]
            if any(name not in header for name in required):
                return None
            with warnings.catch_warnings():  # "input contained no data": the fallback says it
                warnings.simplefilter("ignore")
                table = np.loadtxt(stream, delimiter=",", ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if table.shape[0] == 0 or table.shape[1] != len(header):
        return None
    return {name: np.ascontiguousarray(table[:, header.index(name)]) for name in required}


def read_trajectory(path):
    """Reads a kneecosim trajectory.csv into {column: float array}."""
    return read_columns(path, TRAJECTORY_COLUMNS)


def read_grid(path):
    """Reads a long-format ``t,x,value`` CSV into (t, x, U) with U[i, j] = u(t[i], x[j]).

    t and x are the sorted unique values found in the file, whatever the row order;
    every (t, x) pair must occur exactly once.
    """
    columns = read_columns(path, GRID_COLUMNS)
    t, x, value = columns["t"], columns["x"], columns["value"]
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise InputError(path, "t and x must be finite numbers")
    t_axis, t_index = np.unique(t, return_inverse=True)
    x_axis, x_index = np.unique(x, return_inverse=True)
    if len(t_axis) < 2 or len(x_axis) < 2:
        raise InputError(path, f"a surface needs at least 2 values of t and of x "
                               f"(got {len(t_axis)} and {len(x_axis)})")
    counts = np.zeros((len(t_axis), len(x_axis)), dtype=int)
    np.add.at(counts, (t_index, x_index), 1)
    if np.any(counts > 1):
        i, j = np.argwhere(counts > 1)[0]
        raise InputError(path, f"(t, x) = ({t_axis[i]:g}, {x_axis[j]:g}) occurs {counts[i, j]} times")
    if np.any(counts == 0):
        absent = int(np.count_nonzero(counts == 0))
        raise InputError(path, f"incomplete grid: {absent} of {counts.size} (t, x) points "
                               f"({len(t_axis)} t x {len(x_axis)} x) are missing")
    field = np.empty((len(t_axis), len(x_axis)))
    field[t_index, x_index] = value
    return t_axis, x_axis, field


def parse_runs(specs):
    """Parses --run VALUE=CSVPATH options into [(value, path)] sorted by value.

    The sort is numeric when every VALUE is a number, otherwise the command-line
    order is kept.
    """
    runs = []
    for spec in specs:
        value, separator, path = spec.partition("=")
        value = value.strip()
        if not separator or not value or not path:
            raise InputError(spec, "--run expects VALUE=CSVPATH")
        runs.append((value, path))
    try:
        return sorted(runs, key=lambda run: float(run[0]))
    except ValueError:
        return runs


# -------------------------------------------------------------------------- output


def save_png(figure, path):
    """Saves `figure` as a PNG at `path` through a temporary file and an atomic rename."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(path, f"output folder {folder} does not exist")
    try:
        descriptor, temporary = tempfile.mkstemp(
            dir=folder, prefix="." + os.path.basename(path) + ".", suffix=".partial")
    except OSError as error:
        raise InputError(path, f"cannot write in {folder}: {error.strerror or error}") from None
    try:
        with os.fdopen(descriptor, "wb") as stream:
            # zlib level 1: a fifth of the encoding time for PNGs about 20 % larger.
            figure.savefig(stream, format="png", dpi=DPI, pil_kwargs={"compress_level": 1})
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp makes the file 0600
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


def new_figure(rows, columns, width_per_column=6.0, height_per_row=3.6, legend_width=0.0):
    """A figure with a rows x columns grid of axes sharing the t axis.

    The margins are fixed (in inches; `legend_width` more on the right for a
    legend beside the panels) rather than found by matplotlib's constrained
    layout, which costs more than drawing the figure itself.
    """
    width = width_per_column * columns + legend_width
    height = height_per_row * rows
    figure = Figure(figsize=(width, height))
    # 1.0 in on top: the figure's title clear of the first row's panel titles.
    figure.subplots_adjust(left=0.85 / width, right=1.0 - (0.2 + legend_width) / width,
                           bottom=0.6 / height, top=1.0 - 1.0 / height,
                           wspace=0.9 / width_per_column, hspace=0.75 / height_per_row)
    axes = figure.subplots(rows, columns, sharex=True, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(TIME_LABEL)
    return figure, axes


def label_axes(ax, title, ylabel):
    """Sets a panel's title and y label."""
    ax.set_title(title, y=1.0)  # a fixed y: matplotlib skips placing it by every tick's bounding box
    ax.set_ylabel(ylabel)


# ----------------------------------------------------------------------- commands


def command_single(args):
    """Draws one run's knee angles and velocities (and the crank with --crank)."""
    data = read_trajectory(args.csv)
    figure, axes = new_figure(3 if args.crank else 2, 2)
    panels = KNEE_PANELS["fig6"]
    if args.crank:
        panels += (
            ("crank_theta", r"Crank angle $\theta(t)$", r"$\theta$ (rad)"),
            ("crank_omega", r"Crank speed $\omega(t)$", r"$\omega$ (rad/s)"),
        )
    colours = {"left": "tab:blue", "right": "tab:red", "crank": "tab:green"}
    for ax, (column, title, ylabel) in zip(axes.flat, panels):
        ax.plot(data["t"], data[column], color=colours[column.split("_")[0]], linewidth=1.2)
        label_axes(ax, title, ylabel)
    figure.suptitle(args.title if args.title is not None else "Knee extension-flexion cycle")
    save_png(figure, args.out)


COMPARE_COLUMNS = (
    ("left_q", "left knee q (rad)"), ("left_qdot", "left knee q' (rad/s)"),
    ("right_q", "right knee q (rad)"), ("right_qdot", "right knee q' (rad/s)"),
    ("left_torque", "left drive c T (normalized)"),
    ("right_torque", "right drive c_R T (normalized)"),
    ("crank_theta", "crank theta (rad)"), ("crank_omega", "crank omega (rad/s)"),
)


def command_compare(args):
    """Draws |A - B| of every column of two runs over time (log scale), one panel a column."""
    a = read_trajectory(args.a)
    b = read_trajectory(args.b)
    if len(a["t"]) != len(b["t"]) or not np.array_equal(a["t"], b["t"]):
        raise InputError(args.b, f"not on the time grid of {args.a}")
    figure, axes = new_figure(4, 2, height_per_row=2.6)
    for ax, (column, label) in zip(axes.flat, COMPARE_COLUMNS):
        difference = np.abs(a[column] - b[column])
        positive = difference > 0
        if positive.any():
            ax.semilogy(a["t"][positive], difference[positive], color="tab:purple",
                        linewidth=0.8)
            # Sixteen decades under the largest: what double precision can tell apart.
            largest = difference[positive].max()
            ax.set_ylim(max(difference[positive].min(), largest * 1e-16) / 2, largest * 2)
        else:
            ax.text(0.5, 0.5, "identical", transform=ax.transAxes, ha="center", va="center")
            ax.set_yticks([])
        label_axes(ax, label, "|A - B|")
    figure.suptitle(args.title if args.title else "Difference between two runs", y=0.995)
    save_png(figure, args.out)


# The swept keys' units in the legend: x in cm (docs/model.md) on every entry; J, a, b are in the
# paper's normalized units, said once in the legend's title.
SWEEP_UNITS = {"x": " cm"}
SWEEP_LEGEND_TITLE = {"J": "J (normalized)", "a": "a (normalized)", "b": "b (normalized)"}


def command_sweep(args):
    """Overlays the runs of a parameter sweep, one line per run."""
    runs = parse_runs(args.run)
    loaded = [(value, read_trajectory(path)) for value, path in runs]
    panels = KNEE_PANELS[args.figure]
    legend_columns = 2 if len(loaded) > 14 else 1
    figure, axes = new_figure(*SWEEP_GRID[args.figure], legend_width=1.4 * legend_columns)
    colormap = colormaps["viridis"]
    # Stop short of viridis' pale yellow end, which is hard to see on white.
    shades = np.linspace(0.0, 0.9, len(loaded)) if len(loaded) > 1 else [0.0]
    for shade, (value, data) in zip(shades, loaded):
        for ax, (column, _, _) in zip(axes.flat, panels):
            ax.plot(data["t"], data[column], color=colormap(shade), linewidth=1.1,
                    label=f"{args.key} = {value}{SWEEP_UNITS.get(args.key, '')}")
    for ax, (_, title, ylabel) in zip(axes.flat, panels):
        label_axes(ax, title, ylabel)
    # One legend for the whole figure, beside the top-right panel.
    axes[0, -1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                       ncol=legend_columns, fontsize="small",
                       title=SWEEP_LEGEND_TITLE.get(args.key), title_fontsize="small")
    title = args.title if args.title is not None else SWEEP_DEFAULT_TITLE[args.figure].format(key=args.key)
    figure.suptitle(title)
    save_png(figure, args.out)


def surface_figure(t, x, field, title, left_title, right_title):
    """Two 3D surfaces over (t, x): `field` on the left, -`field` on the right."""
    figure = Figure(figsize=(13.0, 5.8), layout="constrained")
    grid_t, grid_x = np.meshgrid(t, x, indexing="ij")
    for position, (sign, subtitle) in enumerate(((1.0, left_title), (-1.0, right_title)), start=1):
        ax = figure.add_subplot(1, 2, position, projection="3d")
        # At most SURFACE_T x SURFACE_X facets: fine enough for v = sin(5 t) over 10 s.
        ax.plot_surface(grid_t, grid_x, sign * field, cmap="viridis",
                        rcount=min(SURFACE_T, len(t)), ccount=min(SURFACE_X, len(x)),
                        linewidth=0, antialiased=True)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel("x (cm)")
        ax.set_zlabel("u")
        ax.set_title(subtitle)
        ax.view_init(elev=28, azim=-60)
    figure.suptitle(title)
    return figure


def command_analytic(args):
    """Draws the kink-antikink, soliton-antisoliton and kink-soliton surfaces."""
    if not os.path.isdir(args.dir):
        raise InputError(args.dir, "not a folder")
    grids = [read_grid(os.path.join(args.dir, name)) for name, *_ in ANALYTIC_FIGURES]
    for (t, x, field), (_, png, title, left, right) in zip(grids, ANALYTIC_FIGURES):
        save_png(surface_figure(t, x, field, title, left, right), os.path.join(args.dir, png))


def warm_up():
    """Draws a small throw-away figure: loads the fonts, mathtext and the PNG encoder."""
    figure, axes = new_figure(1, 1, 2.0, 2.5)  # the fixed margins need 1.6 in of height
    axes[0, 0].plot([0.0, 1.0], [0.0, 1.0])
    label_axes(axes[0, 0], LEFT_TITLE, VELOCITY_LABEL + ANGLE_LABEL + r"$\theta\omega$")
    figure.suptitle("warm-up")
    figure.savefig(io.BytesIO(), format="png", dpi=DPI, pil_kwargs={"compress_level": 1})


def command_serve(args):
    """Draws figures on request, so that one process (started before a run steps) draws them all.

    Reads requests from the socket on file descriptor --fd, one per line: a JSON
    array of the arguments of one other subcommand.  Answers each with one line,
    ``ok`` or ``failed`` (the reason on stderr, as the subcommand gives it).  Ends
    at the end of its input.
    """
    connection = socket.socket(fileno=args.fd)
    warm_up()  # while the run steps, before the first request arrives
    for line in connection.makefile("rb"):
        try:
            arguments = json.loads(line)
            if not isinstance(arguments, list) or arguments[:1] == ["serve"]:
                raise ValueError(f"not a plot command: {line!r}")
            status = main([str(argument) for argument in arguments])
        except SystemExit as exit_request:  # argparse's errors
            status = exit_request.code if isinstance(exit_request.code, int) else 2
        except Exception:  # noqa: BLE001  (any failure is one failed figure, not the server's end)
            traceback.print_exc()
            status = 1
        try:
            connection.sendall(b"ok\n" if status == 0 else b"failed\n")
        except OSError:
            return  # kneecosim is gone: nobody wants the next figure


# ---------------------------------------------------------------------- animation

ANIMATION_FPS = {"mp4": 30, "gif": 20}  # gif: 20 fps is a whole 5 cs frame delay
ANIMATION_SIZE_IN = {"mp4": (6.4, 4.8), "gif": (4.8, 3.6)}  # at 100 dpi: 640x480, 480x360
ANIMATION_DPI = 100
LEG_COLOURS = {"left": "tab:blue", "right": "tab:red"}


def read_run_parameters(path):
    """The resolved scenario parameters of a run: run.json's "parameters" (crank and cosim)."""
    try:
        with open(path) as stream:
            record = json.load(stream)
    except OSError as error:
        raise InputError(path, error.strerror or str(error)) from None
    except ValueError as error:
        raise InputError(path, f"not a JSON file ({error})") from None
    crank = record.get("parameters", {}).get("crank") if isinstance(record, dict) else None
    if not isinstance(crank, dict):
        raise InputError(path, "no parameters.crank: not the run.json of a kneecosim run")
    names = ("radius", "thigh", "shank", "hip_x", "hip_y", "q0", "amplitude")
    if crank.get("kinematics") not in ("cosine", "planar") or not all(
            isinstance(crank.get(name), (int, float)) for name in names):
        raise InputError(path, "parameters.crank lacks kinematics or the leg geometry "
                               "(radius, thigh, shank, hip_x, hip_y, q0, amplitude)")
    return record.get("scenario", "run"), crank


def rotate(vector, angle):
    """`vector` (2,) rotated counterclockwise by `angle` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]])


def planar_reference_angle(crank, phase):
    """The knee flexion (pi - gamma) of the planar two-link leg whose foot is on the pedal."""
    pedal = crank["radius"] * np.array([np.cos(phase), np.sin(phase)])
    d2 = float(np.sum((pedal - np.array([crank["hip_x"], crank["hip_y"]])) ** 2))
    thigh, shank = crank["thigh"], crank["shank"]
    return np.pi - np.arccos(np.clip((thigh ** 2 + shank ** 2 - d2) / (2 * thigh * shank), -1, 1))


def drawn_flexion(crank, side, theta, q):
    """The knee flexion drawn for knee angle q on the planar leg geometry.

    planar: q itself.  cosine: the map has no geometry of its own, so the leg is drawn on the
    planar one (the run's crank.radius, thigh, shank, hip_x, hip_y) at the pedal's angle plus
    the knee's lag behind what the cosine map asks, q - q_ref: the feet are on the pedals when
    the knee follows its pedal, and off them by as much as it does not.
    """
    if crank["kinematics"] == "planar":
        return q
    phase = theta if side == "left" else theta + np.pi
    return planar_reference_angle(crank, phase) + (q - reference_angle(crank, side, theta))


def leg_points(crank, side, theta, q):
    """Hip, knee and foot ((x, y), m) of one leg with knee angle q, and its pedal.

    Crank centre at the origin, x forward, y up; the leg's pedal is at phase
    theta (left) or theta + pi (right).  Both maps are drawn on the run's planar
    leg geometry: the thigh points where the two-link leg reaching the pedal
    puts it (law of cosines, knee forward of the hip-pedal line); the shank
    leaves the knee at the drawn flexion (drawn_flexion), so the foot sits off
    the pedal by the cleat's give.
    """
    phase = theta if side == "left" else theta + np.pi
    pedal = crank["radius"] * np.array([np.cos(phase), np.sin(phase)])
    thigh, shank = crank["thigh"], crank["shank"]
    hip = np.array([crank["hip_x"], crank["hip_y"]])
    to_pedal = pedal - hip
    distance = float(np.hypot(*to_pedal))
    cos_hip = np.clip((thigh ** 2 + distance ** 2 - shank ** 2) / (2 * thigh * distance), -1, 1)
    thigh_direction = rotate(to_pedal / distance, np.arccos(cos_hip))  # knee forward (+x)
    knee = hip + thigh * thigh_direction
    # Straight leg (flexion 0): the shank goes on along the thigh; flexion turns it back.
    foot = knee + shank * rotate(thigh_direction, -drawn_flexion(crank, side, theta, q))
    return hip, knee, foot, pedal


def reference_angle(crank, side, theta):
    """q_ref, the knee angle the pedal asks for: q0 + A cos(phase), or planar pi - gamma."""
    phase = theta if side == "left" else theta + np.pi
    if crank["kinematics"] != "planar":
        return crank["q0"] + crank["amplitude"] * np.cos(phase)
    return planar_reference_angle(crank, phase)


def animation_figure(crank, name, fmt):
    """The animation's figure and its artists, before any frame is drawn.

    Returns (figure, ax, text, legend, crank_arm, legs, ghosts, cleats): the text block on the
    left, the drawing on the right, the legend under both (tests/plot_script_test.sh checks
    that none overlaps another at the GIF's 480x360).
    """
    planar = crank["kinematics"] == "planar"
    figure = Figure(figsize=ANIMATION_SIZE_IN[fmt], dpi=ANIMATION_DPI)
    # The text block on the left, the drawing on the right, the legend under both: nothing
    # overlaps at 480x360 (gif) or 640x480 (mp4).
    figure.subplots_adjust(left=0.40, right=0.99, bottom=0.17, top=0.91)
    ax = figure.add_subplot(1, 1, 1)
    ax.set_aspect("equal")
    ax.set_axis_off()
    reach = crank["thigh"] + crank["shank"]
    ax.set_xlim(crank["hip_x"] - 0.3 * reach, max(crank["hip_x"] + 1.05 * reach,
                                                   crank["radius"] * 1.3))
    ax.set_ylim(-crank["radius"] - 0.2 * reach, crank["hip_y"] + 0.15 * reach)
    figure.suptitle(f"{name}: " + ("planar two-link legs on the crank" if planar else
                                   "cosine pedal map, drawn on the planar leg"),
                    fontsize="medium")
    ax.add_patch(matplotlib.patches.Circle((0, 0), crank["radius"], fill=False, color="0.5"))
    crank_arm, = ax.plot([], [], color="0.2", linewidth=3, solid_capstyle="round")
    ax.plot([crank["hip_x"]], [crank["hip_y"]], "s", color="0.3", markersize=7)  # the saddle
    legs, ghosts, cleats = {}, {}, {}
    for side, colour in LEG_COLOURS.items():
        # The leg the pedal asks for (q_ref), thin, behind the leg as it is (q).
        ghosts[side], = ax.plot([], [], "-", color=colour, alpha=0.35, linewidth=1.5,
                                label=f"{side}: asked by its pedal")
        legs[side], = ax.plot([], [], "o-", color=colour, linewidth=3, markersize=5,
                              label=f"{side} leg")
        cleats[side], = ax.plot([], [], ":", color=colour, linewidth=1.5)
    handles = [legs["left"], legs["right"], ghosts["left"], ghosts["right"]]
    legend = figure.legend(handles=handles, loc="lower center", ncol=2, fontsize="x-small",
                           frameon=False, bbox_to_anchor=(0.5, 0.0))
    text = figure.text(0.02, 0.86, "", fontsize="x-small", family="monospace",
                       verticalalignment="top")
    return figure, ax, text, legend, crank_arm, legs, ghosts, cleats


def command_animate(args):
    """Writes the stick-figure animation of a finished run at real time (ffmpeg encodes)."""
    import matplotlib.animation as animation  # only here: the plots do not need it

    name, crank = read_run_parameters(args.run_json)
    data = read_trajectory(args.csv)
    fmt = args.format
    if not args.out.endswith("." + fmt):
        raise InputError(args.out, f"--format {fmt} needs a file name ending in .{fmt}")
    if os.path.exists(args.out):
        raise InputError(args.out, "exists already; choose another --out")
    if not animation.FFMpegWriter.isAvailable():
        raise InputError("ffmpeg", "not found (Debian package ffmpeg)")
    t = data["t"]
    fps = ANIMATION_FPS[fmt]
    frames = max(1, int(round(t[-1] * fps)))  # real time: frame i shows t = i / fps
    step = t[1] - t[0] if len(t) > 1 else 1.0
    rows = np.clip(np.rint(np.arange(frames) / fps / step).astype(int), 0, len(t) - 1)

    planar = crank["kinematics"] == "planar"
    figure, ax, text, _, crank_arm, legs, ghosts, cleats = animation_figure(crank, name, fmt)

    def draw(frame):
        row = rows[frame]
        theta = data["crank_theta"][row]
        knees = {"left": data["left_q"][row], "right": data["right_q"][row]}
        pedals = []
        for side in LEG_COLOURS:
            hip, knee, foot, pedal = leg_points(crank, side, theta, knees[side])
            legs[side].set_data([hip[0], knee[0], foot[0]], [hip[1], knee[1], foot[1]])
            # The foot's offset from its pedal: the cleat's give.
            cleats[side].set_data([foot[0], pedal[0]], [foot[1], pedal[1]])
            hip, knee, foot, _ = leg_points(crank, side, theta, reference_angle(crank, side, theta))
            ghosts[side].set_data([hip[0], knee[0], foot[0]], [hip[1], knee[1], foot[1]])
            pedals.append(pedal)
        crank_arm.set_data([pedals[0][0], pedals[1][0]], [pedals[0][1], pedals[1][1]])
        text.set_text(f"t = {frame / fps:5.2f} s\n\n"
                      f"left knee\n q = {knees['left']:+.3f} rad\n"
                      f"     ({np.degrees(knees['left']):+6.1f} deg)\n\n"
                      f"right knee\n q = {knees['right']:+.3f} rad\n"
                      f"     ({np.degrees(knees['right']):+6.1f} deg)\n\n"
                      f"crank\n theta = {np.degrees(theta) % 360:5.1f} deg\n"
                      f" {data['crank_omega'][row] * 60 / (2 * np.pi):5.1f} rpm")

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder):
        raise InputError(args.out, f"output folder {folder} does not exist")
    descriptor, temporary = tempfile.mkstemp(
        dir=folder, prefix="." + os.path.basename(args.out) + ".", suffix=".partial." + fmt)
    os.close(descriptor)
    try:
        writer = animation.FFMpegWriter(fps=fps, codec="h264" if fmt == "mp4" else None,
                                        extra_args=["-loglevel", "error"])
        with writer.saving(figure, temporary, ANIMATION_DPI):
            for frame in range(frames):
                draw(frame)
                writer.grab_frame()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, args.out)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


# -------------------------------------------------------------------------- main


def build_parser():
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Plots for kneecosim, the knee extension-flexion co-simulation of bicycle "
                    "riding. Writes 150 dpi PNGs; bad input gives one line on stderr and exit "
                    "status 2.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    single = commands.add_parser(
        "single", help="one run: knee q(t) and q'(t) (paper Fig. 6 layout)",
        description="Plot one run's trajectory.csv: a 2x2 grid of the left knee's angle q(t) and "
                    "angular velocity q'(t) (top row) and the right knee's (bottom row); with "
                    "--crank a third row with the crank angle theta(t) and speed omega(t).")
    single.add_argument("--csv", required=True, metavar="PATH", help="trajectory.csv of the run")
    single.add_argument("--out", required=True, metavar="PNG", help="PNG file to write")
    single.add_argument("--title", metavar="TEXT", help="figure title (default: a generic one)")
    single.add_argument("--crank", action="store_true", help="add a row with the crank angle and speed")
    single.set_defaults(handler=command_single)

    sweep = commands.add_parser(
        "sweep", help="overlay of a parameter sweep (paper Figs. 6-8)",
        description="Overlay the runs of a parameter sweep, one line per run labelled "
                    "'KEY = VALUE', coloured with viridis in order of VALUE. fig6: 2x2 grid of q "
                    "and q' of both knees (x sweep); fig7 (J sweep) and fig8 (a sweep): 1x2 grid "
                    "of the angular velocity q'(t) of the left and right knee.")
    sweep.add_argument("--out", required=True, metavar="PNG", help="PNG file to write")
    sweep.add_argument("--figure", required=True, choices=sorted(KNEE_PANELS),
                       help="layout: fig6 (q and q', 2x2) or fig7/fig8 (q' only, 1x2)")
    sweep.add_argument("--key", required=True, metavar="KEY",
                       help="name of the swept parameter, used in the legend (e.g. J)")
    sweep.add_argument("--run", required=True, action="append", metavar="VALUE=CSVPATH",
                       help="one run: parameter value and its trajectory.csv; repeat per run")
    sweep.add_argument("--title", metavar="TEXT", help="figure title (default: names KEY and the paper figure)")
    sweep.set_defaults(handler=command_sweep)

    compare = commands.add_parser(
        "compare", help="|A - B| of every column of two runs over time",
        description="Plot the absolute difference of every column of two trajectory.csv files "
                    "on the same time grid, one panel per column, on a log scale.")
    compare.add_argument("--a", required=True, metavar="PATH", help="trajectory.csv of run A")
    compare.add_argument("--b", required=True, metavar="PATH", help="trajectory.csv of run B")
    compare.add_argument("--out", required=True, metavar="PNG", help="PNG file to write")
    compare.add_argument("--title", metavar="TEXT", help="figure title")
    compare.set_defaults(handler=command_compare)

    analytic = commands.add_parser(
        "analytic", help="3D surfaces of the kink, soliton and kink-soliton fields (paper Figs. 2-4)",
        description="Read kink.csv, soliton.csv and kink_soliton.csv (header t,x,value, long "
                    "format, any row order) from DIR and write fig2_kink_antikink.png, "
                    "fig3_soliton_antisoliton.png and fig4_kink_soliton.png into DIR: each the "
                    "field (prime mover, left) and its negative (antagonist, right) as 3D "
                    "surfaces over t and x.")
    analytic.add_argument("--dir", required=True, metavar="DIR", help="folder with the three CSV grids")
    analytic.set_defaults(handler=command_analytic)

    animate = commands.add_parser(
        "animate", help="stick-figure animation of a finished run at real time (mp4 or gif)",
        description="Draw the legs and the crank of a finished run, one frame per 1/fps s of "
                    "simulated time (mp4: 30 fps, gif: 20 fps), with the knee angles and the "
                    "crank angle, and encode them with ffmpeg. The leg geometry is the run's "
                    "planar two-link leg when its crank.kinematics is planar, a schematic for "
                    "the cosine map.")
    animate.add_argument("--csv", required=True, metavar="PATH", help="trajectory.csv of the run")
    animate.add_argument("--run-json", required=True, metavar="PATH", help="run.json of the run")
    animate.add_argument("--out", required=True, metavar="FILE", help="video file to write (must not exist)")
    animate.add_argument("--format", required=True, choices=sorted(ANIMATION_FPS), help="mp4 (H.264) or gif")
    animate.set_defaults(handler=command_animate)

    serve = commands.add_parser(
        "serve", help="draw figures on request (kneecosim starts one per run or sweep)",
        description="Read requests, one per line, from the socket on file descriptor FD: a JSON "
                    "array of the arguments of one of the other subcommands; answer each with a "
                    "line 'ok' or 'failed'. Ends at the end of the input.")
    serve.add_argument("--fd", required=True, type=int, metavar="FD", help="the socket's file descriptor")
    serve.set_defaults(handler=command_serve)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.handler(args)
    except InputError as error:
        line = f"{PROG}: {error.file}: {error.message}"
        print(line.replace("\r", " ").replace("\n", " "), file=sys.stderr)  # exactly one line
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
