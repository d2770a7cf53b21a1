#!/bin/bash
# Test of tools/kneecosim_plot.py: usage `bash tests/plot_script_test.sh PATH/TO/kneecosim_plot.py`.
#
# Generates small synthetic inputs in a temporary folder, runs every subcommand and checks that
# each PNG exists, has the PNG signature and is larger than 10 kB; then checks that bad input
# (a missing CSV, a CSV lacking a column) gives exit status 2, exactly one line on stderr and no
# PNG. Exits non-zero with a message naming the failed check on the first failure.
set -euo pipefail

if [[ $# -ne 1 ]]; then
  echo "usage: $0 PATH/TO/kneecosim_plot.py" >&2
  exit 64
fi
script=$(realpath "$1")
python=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# Runs the plot script; fails the test (showing its stderr) if it does not exit 0.
plot() {
  if ! "$python" "$script" "$@" 2>"$work/stderr"; then
    cat "$work/stderr" >&2
    fail "kneecosim_plot.py $* exited non-zero"
  fi
}

# check_png FILE: exists, starts with the PNG signature, is larger than 10 kB.
check_png() {
  local file=$1
  [[ -f $file ]] || fail "$file was not written"
  [[ $(head -c 4 "$file" | od -An -tx1 | tr -d ' \n') == 89504e47 ]] \
    || fail "$file does not start with the PNG signature"
  local size
  size=$(stat -c %s "$file")
  ((size > 10240)) || fail "$file is only $size bytes (want > 10 kB)"
}

# check_no_leftovers DIR WHAT: no PNG (and no temporary file) is left in DIR.
check_no_leftovers() {
  local dir=$1 what=$2
  if [[ -n $(find "$dir" -maxdepth 1 \( -name '*.png' -o -name '*.partial' \) -print -quit) ]]; then
    fail "$what: a PNG or temporary file was left behind in $dir"
  fi
}

# expect_bad_input WHAT ARGS...: exit status 2, one line on stderr starting "kneecosim_plot: ".
expect_bad_input() {
  local what=$1 status=0
  shift
  "$python" "$script" "$@" >"$work/stdout" 2>"$work/stderr" || status=$?
  ((status == 2)) || { cat "$work/stderr" >&2; fail "$what: exit status $status, want 2"; }
  local lines
  lines=$(wc -l <"$work/stderr")
  ((lines == 1)) || { cat "$work/stderr" >&2; fail "$what: $lines lines on stderr, want 1"; }
  grep -q '^kneecosim_plot: ' "$work/stderr" || fail "$what: stderr does not start with 'kneecosim_plot: '"
}

# trajectory FILE AMPLITUDE [DROP_COLUMN]: 200 rows of sine/cosine columns, 10 s long.
trajectory() {
  awk -v amplitude="$2" -v drop="${3:-}" 'BEGIN {
    n = split("t,left_q,left_qdot,left_torque,right_q,right_qdot,right_torque,crank_theta,crank_omega", name, ",")
    for (row = -1; row < 200; row++) {
      t = row * 0.05
      v[1] = t
      v[2] = amplitude * sin(t); v[3] = amplitude * cos(t); v[4] = 0.5 * sin(2 * t)
      v[5] = -amplitude * sin(t - 0.1); v[6] = -amplitude * cos(t - 0.1); v[7] = 0.25 * sin(2 * t)
      v[8] = 0.8 * t + 0.3 * sin(t); v[9] = 0.8 + 0.3 * cos(t)
      line = ""
      for (i = 1; i <= n; i++) {
        if (name[i] == drop) continue
        field = row < 0 ? name[i] : sprintf("%.17g", v[i])
        line = line == "" ? field : line "," field
      }
      print line
    }
  }' >"$1"
}

# grid FILE KIND: a 30 x 25 long-format t,x,value grid, x varying slowest (not t).
grid() {
  awk -v kind="$2" 'function atan_exp(z) { return atan2(exp(z), 1) }
  BEGIN {
    print "t,x,value"
    for (j = 0; j < 25; j++) {
      x = -4 + j * 8 / 24
      for (i = 0; i < 30; i++) {
        t = i * 10 / 29
        v = sin(5 * t); if (v > 0.99) v = 0.99; if (v < -0.99) v = -0.99
        z = (x - t * v) / sqrt(1 - v * v); if (z > 30) z = 30; if (z < -30) z = -30
        s = 2 / (exp(x - t + 0.1) + exp(-(x - t + 0.1)))
        if (kind == "kink") u = 4 * atan_exp(z)
        else if (kind == "soliton") u = s
        else u = atan_exp(z) * s
        printf "%.17g,%.17g,%.17g\n", t, x, u
      }
    }
  }' >"$1"
}

# --- single -------------------------------------------------------------------------------------
trajectory "$work/trajectory.csv" 1.0
mkdir "$work/single"
plot single --csv "$work/trajectory.csv" --out "$work/single/knees.png" --title "Synthetic run"
check_png "$work/single/knees.png"
plot single --csv "$work/trajectory.csv" --out "$work/single/knees_crank.png" --crank
check_png "$work/single/knees_crank.png"
[[ $(find "$work/single" -mindepth 1 | wc -l) -eq 2 ]] || fail "single: files other than the two PNGs were created"

# --- sweep --------------------------------------------------------------------------------------
runs=()
for value in 12 1 6; do  # deliberately out of order: the script sorts by value
  trajectory "$work/J$value.csv" "$(awk -v j="$value" 'BEGIN { print 2 / j }')"
  runs+=(--run "$value=$work/J$value.csv")
done
plot sweep --out "$work/fig7.png" --figure fig7 --key J "${runs[@]}"
check_png "$work/fig7.png"
trajectory "$work/x1.csv" 0.5
trajectory "$work/x2.csv" 1.0
plot sweep --out "$work/fig6.png" --figure fig6 --key x --run "1=$work/x1.csv" --run "2=$work/x2.csv" \
  --title "Synthetic x sweep"
check_png "$work/fig6.png"

# --- analytic -----------------------------------------------------------------------------------
mkdir "$work/analytic"
grid "$work/analytic/kink.csv" kink
grid "$work/analytic/soliton.csv" soliton
grid "$work/analytic/kink_soliton.csv" kink_soliton
plot analytic --dir "$work/analytic"
for png in fig2_kink_antikink.png fig3_soliton_antisoliton.png fig4_kink_soliton.png; do
  check_png "$work/analytic/$png"
done

# --- bad input ----------------------------------------------------------------------------------
mkdir "$work/bad"
expect_bad_input "single, missing CSV" single --csv "$work/bad/absent.csv" --out "$work/bad/out.png"
check_no_leftovers "$work/bad" "single, missing CSV"
trajectory "$work/bad/no_qdot.csv" 1.0 right_qdot
expect_bad_input "single, CSV lacking right_qdot" single --csv "$work/bad/no_qdot.csv" --out "$work/bad/out.png"
grep -q 'right_qdot' "$work/stderr" || fail "single, CSV lacking right_qdot: stderr does not name the column"
check_no_leftovers "$work/bad" "single, CSV lacking right_qdot"
expect_bad_input "sweep, one run lacking a column" sweep --out "$work/bad/out.png" --figure fig8 --key a \
  --run "1=$work/x1.csv" --run "2=$work/bad/no_qdot.csv"
check_no_leftovers "$work/bad" "sweep, one run lacking a column"
head -n 1 "$work/trajectory.csv" >"$work/bad/header_only.csv"
expect_bad_input "single, CSV with no data rows" single --csv "$work/bad/header_only.csv" --out "$work/bad/out.png"
check_no_leftovers "$work/bad" "single, CSV with no data rows"
cp "$work/analytic/kink.csv" "$work/analytic/soliton.csv" "$work/bad/"
expect_bad_input "analytic, missing kink_soliton.csv" analytic --dir "$work/bad"
check_no_leftovers "$work/bad" "analytic, missing kink_soliton.csv"

# --- compare, and the pictures of issue 19 item 5 -------------------------------------------------
plot compare --a "$work/x1.csv" --b "$work/x2.csv" --out "$work/compare.png" --title "x1 - x2"
check_png "$work/compare.png"
expect_bad_input "compare, CSV lacking a column" compare --a "$work/x1.csv" \
  --b "$work/bad/no_qdot.csv" --out "$work/bad/out.png"
check_no_leftovers "$work/bad" "compare, CSV lacking a column"
# The animation's geometry and layout, checked on the script's own functions: a knee at the
# angle its pedal asks for has its foot on the pedal, with either pedal map (the cosine map is
# drawn on the planar leg); a sweep of x says its unit; the legend names both pedals' legs; in
# the 480x360 GIF frame the text block, the legend and the drawing do not overlap.
"$python" - "$script" <<'EOF' || fail "the animation's geometry or layout (see above)"
import importlib.util, sys
import numpy as np
spec = importlib.util.spec_from_file_location("kp", sys.argv[1])
kp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(kp)
failures = []
# The shipped planar geometry (crank.radius, thigh, shank, hip_x, hip_y defaults).
crank = {"radius": 0.17, "thigh": 0.46, "shank": 0.46, "hip_x": -0.15, "hip_y": 0.7,
         "q0": 0.5, "amplitude": 0.5}
for kinematics in ("cosine", "planar"):
    crank["kinematics"] = kinematics
    for theta in np.linspace(0.0, 2 * np.pi, 13):
        for side in ("left", "right"):
            q_ref = kp.reference_angle(crank, side, theta)
            hip, knee, foot, pedal = kp.leg_points(crank, side, theta, q_ref)
            if np.hypot(*(foot - pedal)) > 1e-9:
                failures.append(f"{kinematics} {side} theta {theta:.2f}: the foot is "
                                f"{np.hypot(*(foot - pedal)):.3f} m off its pedal at q = q_ref")
            if abs(np.hypot(*(knee - hip)) - crank["thigh"]) > 1e-9:
                failures.append(f"{kinematics} {side}: the thigh is not {crank['thigh']} m")
if kp.SWEEP_UNITS.get("x") != " cm":
    failures.append("a sweep of x does not say cm")
if failures:
    print("\n".join(failures))
    sys.exit(1)
EOF
"$python" - "$script" <<'EOF' || fail "the animation's layout (see above)"
import importlib.util, sys
from matplotlib.backends.backend_agg import FigureCanvasAgg
spec = importlib.util.spec_from_file_location("kp", sys.argv[1])
kp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(kp)
# The shipped planar geometry (crank.radius, thigh, shank, hip_x, hip_y defaults).
crank = {"radius": 0.17, "thigh": 0.46, "shank": 0.46, "hip_x": -0.15, "hip_y": 0.7,
         "q0": 0.5, "amplitude": 0.5}
failures = []
kp.warm_up()  # what `serve` draws first (its small figure must fit the fixed margins)
for kinematics in ("cosine", "planar"):
    crank["kinematics"] = kinematics
    for fmt in ("gif", "mp4"):
        figure, ax, text, legend, *_ = kp.animation_figure(crank, "pedaling", fmt)
        text.set_text("t =  9.99 s\n\nleft knee\n q = +0.000 rad\n     ( +0.0 deg)\n\n"
                      "right knee\n q = +0.000 rad\n     ( +0.0 deg)\n\n"
                      "crank\n theta = 359.9 deg\n  60.0 rpm")
        canvas = FigureCanvasAgg(figure)
        canvas.draw()
        renderer = canvas.get_renderer()
        boxes = {"text": text.get_window_extent(renderer),
                 "legend": legend.get_window_extent(renderer),
                 "drawing": ax.get_window_extent(renderer),
                 "title": figure._suptitle.get_window_extent(renderer)}
        names = list(boxes)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                if boxes[a].overlaps(boxes[b]):
                    failures.append(f"{kinematics} {fmt}: the {a} overlaps the {b}")
        labels = [t.get_text() for t in legend.get_texts()]
        for wanted in ("left leg", "right leg", "left: asked by its pedal",
                       "right: asked by its pedal"):
            if wanted not in labels:
                failures.append(f"{kinematics} {fmt}: no legend entry '{wanted}' ({labels})")
if failures:
    print("\n".join(failures))
    sys.exit(1)
EOF

echo "plot_script_test: all checks passed"
