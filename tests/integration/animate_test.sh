#!/usr/bin/env bash
# `kneecosim animate`: a short run gives a video of the run's length at real time, with the
# right frame count (read back with ffprobe), as mp4 and gif, for the cosine and planar maps;
# bad input exits 2 with one line and writes nothing.
# Usage: animate_test.sh KNEECOSIM_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# check, check_summary (tests/lib/test_lib.sh)
# shellcheck source=../lib/test_lib.sh
source "$src/tests/lib/test_lib.sh"
frames() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$1"; }
duration() { ffprobe -v error -show_entries format=duration -of csv=p=0 "$1"; }
rate() { ffprobe -v error -select_streams v:0 -show_entries stream=r_frame_rate -of csv=p=0 "$1"; }
near() { awk -v a="$1" -v b="$2" -v tol="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= tol) }'; }

"$bin" run "$src/scenarios/pedaling.toml" --transport inproc --no-plots --set cosim.t_end=0.5 --out cosine > /dev/null
"$bin" run "$src/scenarios/pedaling.toml" --transport inproc --no-plots --set cosim.t_end=0.5 \
  --set crank.kinematics=planar --out planar > /dev/null

# mp4: 30 fps, so 0.5 s of simulated time is 15 frames and 0.5 s of video.
"$bin" animate cosine > mp4.log
check "mp4 written to the run folder" test -s cosine/animation.mp4
check "mp4 path printed" grep -q "animation: cosine/animation.mp4" mp4.log
check "mp4 is H.264" test "$(ffprobe -v error -select_streams v:0 -show_entries stream=codec_name -of csv=p=0 cosine/animation.mp4)" = h264
check "mp4 30 fps" test "$(rate cosine/animation.mp4)" = "30/1"
check "mp4 15 frames" test "$(frames cosine/animation.mp4)" -eq 15
check "mp4 lasts 0.5 s (real time)" near "$(duration cosine/animation.mp4)" 0.5 0.034
check "no temporary file left" test -z "$(ls -A cosine | grep partial || true)"

# gif: 20 fps, 10 frames.
"$bin" animate cosine --format gif --out cosine.gif > /dev/null
check "gif 10 frames" test "$(frames cosine.gif)" -eq 10
check "gif lasts 0.5 s" near "$(duration cosine.gif)" 0.5 0.051

# planar leg geometry.
"$bin" animate planar --out planar.mp4 > /dev/null
check "planar mp4 15 frames" test "$(frames planar.mp4)" -eq 15

# Bad input: exit 2, one line naming the problem, nothing written.
mkdir not_a_run sweep_like
echo '{"sweep": "model.J", "points": []}' > sweep_like/run.json
bad_case() {  # bad_case NAME EXPECTED_TEXT ARGS...
  local name=$1 expected=$2
  shift 2
  local before
  before=$(find . | sort | md5sum)
  set +e
  "$bin" animate "$@" > /dev/null 2> "$work/err_$name"
  local status=$?
  set -e
  local after
  after=$(find . -not -name "err_$name" | sort | md5sum)
  check "$name exits 2" test $status -eq 2
  check "$name one line" test "$(wc -l < "$work/err_$name")" -eq 1
  check "$name names '$expected'" grep -qF -- "$expected" "$work/err_$name"
  check "$name writes nothing" test "$before" = "$after"
}
bad_case missing_folder "no such folder" nope
bad_case not_a_run_folder "not a run folder" not_a_run
bad_case sweep_folder "a sweep folder" sweep_like
bad_case bad_format "--format avi: not a choice; expected one of mp4, gif" cosine --format avi
bad_case format_extension "needs a file name ending in .gif" cosine --format gif --out x.mp4
bad_case existing_out "exists already" cosine --out cosine.gif
bad_case no_out_folder "no folder" cosine --out missing/x.mp4

check_summary animate
