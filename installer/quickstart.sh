#!/usr/bin/env bash
# The README's commands:
#   bash installer/quickstart.sh demo        install what is missing, build, run the demo
#   bash installer/quickstart.sh test        install what is missing, build, run the whole test suite
#   bash installer/quickstart.sh studio      ... open `cubexr studio` on a simulated cube
#   bash installer/quickstart.sh puzzletime  ... play PuzzleTime with a simulated cube playing itself
# Without a display the two windows open on a virtual one (Xvfb) for 20 / 30 s and leave a screenshot
# (studio.png, puzzletime.png) in the directory it was started from. Arguments after the mode go to the command. With CI=true warnings
# are errors.
set -euo pipefail
caller_dir=$PWD  # the screenshots of a run without a display go where it was started
cd "$(dirname "$0")/.."

mode=${1:-}
case "$mode" in
  demo|test|studio|puzzletime) ;;
  *) echo "usage: bash installer/quickstart.sh demo|test|studio|puzzletime" >&2; exit 2 ;;
esac
shift

bash installer/deps-debian.sh

werror=OFF
[[ "${CI:-}" == "true" ]] && werror=ON
jobs=$(nproc)

cmake --preset release -DCUBEXR_WERROR=$werror >/dev/null
cmake --build --preset release -j "$jobs"

if [[ "$mode" == "demo" ]]; then
  exec build/release/tools/cubexr demo "$@"
fi
if [[ "$mode" == "studio" || "$mode" == "puzzletime" ]]; then
  if [[ "$mode" == "studio" ]]; then
    args=(studio --simulate slow)
    seconds=20
  else
    args=(puzzletime --simulate --autoplay --log "$caller_dir/puzzletime-attempts.csv")
    seconds=30  # level 1 played through
  fi
  if [[ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]]; then
    echo "no display: $mode runs $seconds s on a virtual one (Xvfb), then writes $caller_dir/$mode.png" >&2
    exec xvfb-run -a -s "-screen 0 1600x900x24" build/release/tools/cubexr "${args[@]}" \
      --seconds "$seconds" --screenshot "$caller_dir/$mode.png" "$@"
  fi
  exec build/release/tools/cubexr "${args[@]}" "$@"
fi

# The whole suite: unit, integration (simulated cubes over loopback UDP), then a short fuzz run
# of the wire decoder (CUBEXR_FUZZ_SECONDS, default 30).
ctest --preset release -j "$jobs"

cmake --preset fuzz -DCUBEXR_WERROR=$werror >/dev/null
cmake --build --preset fuzz --target fuzz_decode
corpus=$(mktemp -d)
log=$(mktemp)
if ! build/fuzz/tests/fuzz/fuzz_decode -max_total_time="${CUBEXR_FUZZ_SECONDS:-30}" "$corpus" >"$log" 2>&1; then
  tail -n 40 "$log"
  echo "fuzz_decode: FAILED (crash or sanitizer report above)" >&2
  exit 1
fi
echo "fuzz_decode: $(grep -E '^Done' "$log" || echo 'ran'), no crash"
rm -rf "$corpus" "$log"
