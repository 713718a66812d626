#!/usr/bin/env bash
# The simulated cube seen through a network camera, with the real binary in two processes:
# `cubexr sim --camera-port 0` serves the rendered view as MJPEG over HTTP; `cubexr view` opens
# it like a phone used as a camera (OpenCV's FFmpeg client), detects the cube and writes a
# snapshot with the overlay.
# Usage: camera_end_to_end.sh path/to/cubexr
set -euo pipefail
cubexr=$1
id=02cbe1$(printf '%06x' $(( $$ & 0xFFFFFF )))
dir=$(mktemp -d)
log=$dir/sim.log
# The clean camera (the default, webcam, has a hand over the cube; this checks the plumbing).
"$cubexr" sim --id "$id" --port 0 --camera-port 0 --camera-profile ideal --seconds 30 >"$log" 2>&1 &
sim=$!
trap 'kill $sim 2>/dev/null || true; rm -rf "$dir"' EXIT
# Up to 5 s for the sim to print its camera's URL; the margin grows with CUBEXR_TEST_TIME_SCALE
# (default 1; the sanitizer presets set it).
scale=${CUBEXR_TEST_TIME_SCALE:-1}
[[ "$scale" =~ ^[0-9]+(\.[0-9]*)?$ ]] && awk -v s="$scale" 'BEGIN { exit !(s >= 1) }' || scale=1
polls=$(awk -v s="$scale" 'BEGIN { printf "%d", 50 * s + 0.999 }')
url=
for _ in $(seq "$polls"); do
  url=$(grep -o 'http://[^ ]*/stream.mjpg' "$log" || true)
  [[ -n "$url" ]] && break
  sleep 0.1
done
[[ -n "$url" ]] || { echo "sim printed no camera URL:"; cat "$log"; exit 1; }
echo "camera: $url"

out=$("$cubexr" view --camera "$url" --no-window --frames 15 --snapshot "$dir/view.png" 2>&1)
echo "view: $out"
frames=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) with the cube.s pose.*/\1 \2/p' <<<"$out")
read -r n posed <<<"$frames"
[[ "${n:-0}" -eq 15 ]] || { echo "expected 15 frames"; exit 1; }
(( ${posed:-0} >= 12 )) || { echo "the cube's pose in only ${posed:-0} of 15 frames"; exit 1; }
[[ -s "$dir/view.png" ]] || { echo "no snapshot"; exit 1; }

# No display and no --no-window: a clear error, not a crash.
set +e
DISPLAY= WAYLAND_DISPLAY= "$cubexr" view --camera "$url" --frames 1 >/dev/null 2>"$dir/err"
rc=$?
set -e
[[ $rc -eq 4 ]] && grep -q "no display" "$dir/err" || { echo "view without display: exit $rc"; cat "$dir/err"; exit 1; }
echo "camera end to end: ok"
