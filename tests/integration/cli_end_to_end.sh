#!/usr/bin/env bash
# The judge's path with the real binary: `cubexr sim` in one process, `cubexr discover --json`
# and `cubexr stream --json` in others; then a second host that must be rejected.
# Usage: cli_end_to_end.sh path/to/cubexr
#
# Wall-clock bounds check what the code decides (discover waits its timeout, the cube streams at
# 1 kHz); only their margins for a loaded or instrumented machine grow with
# CUBEXR_TEST_TIME_SCALE (default 1; the sanitizer presets set it). Steps wait for the event they
# need (the sim listening, the owner streaming), not for a fixed time.
set -euo pipefail
cubexr=$1
scale=${CUBEXR_TEST_TIME_SCALE:-1}
[[ "$scale" =~ ^[0-9]+(\.[0-9]*)?$ ]] && awk -v s="$scale" 'BEGIN { exit !(s >= 1) }' || scale=1
scaled_ms() { awk -v m="$1" -v s="$scale" 'BEGIN { printf "%d", m * s + 0.999 }'; }
id=02cbe0$(printf '%06x' $(( $$ & 0xFFFFFF )))   # unique per run: ctest runs tests in parallel
dir=$(mktemp -d)

"$cubexr" sim --id "$id" --port 0 --seconds 60 >"$dir/sim.log" 2>&1 &
sim=$!
owner=
trap 'kill $sim $owner 2>/dev/null || true; rm -rf "$dir"' EXIT

# Waits (polling every 50 ms, at most $2 ms scaled) until file $1 matches the regular expression $3.
wait_for_line() {
  local deadline=$(( $(date +%s%N) / 1000000 + $(scaled_ms "$2") ))
  until grep -qE "$3" "$1" 2>/dev/null; do
    (( $(date +%s%N) / 1000000 < deadline )) || return 1
    sleep 0.05
  done
}
wait_for_line "$dir/sim.log" 10000 "listening on" ||
  { echo "sim is not listening:"; cat "$dir/sim.log"; exit 1; }

# discover waits its whole timeout (no --stop-after): it cannot return before it, and returns
# after it plus the process's start-up and exit, which this machine's load decides, not the code.
# That overhead is measured with a discover that asks nobody for 50 ms; the bound is the timeout,
# the overhead and a margin, scaled.
start=$(date +%s%N)
"$cubexr" discover --timeout 0.05 --only-targets --target 127.0.0.1:9 >/dev/null 2>&1 || true
overhead_ms=$(( ($(date +%s%N) - start) / 1000000 - 50 ))
timeout_ms=500
start=$(date +%s%N)
found=$("$cubexr" discover --json --timeout 0.5 2>/dev/null | grep "\"id\":\"$id\"" || true)
took_ms=$(( ($(date +%s%N) - start) / 1000000 ))
[[ -n "$found" ]] || { echo "discover did not list $id"; exit 1; }
(( took_ms >= timeout_ms )) || { echo "discover returned after $took_ms ms, before its $timeout_ms ms timeout"; exit 1; }
bound_ms=$(( timeout_ms + overhead_ms + $(scaled_ms 750) ))
(( took_ms < bound_ms )) ||
  { echo "discover took $took_ms ms (its timeout $timeout_ms ms, start-up and exit $overhead_ms ms, bound $bound_ms ms)"; exit 1; }
echo "discover: found $id in $took_ms ms (timeout $timeout_ms ms, start-up and exit $overhead_ms ms)"

summary=$("$cubexr" stream --device "$id" --seconds 3 --json 2>/dev/null)
echo "stream: $summary"
field() { sed -n "s/.*\"$1\":\([-0-9.e+]*\).*/\1/p" <<<"$summary"; }
rate=$(field rate_hz); lost=$(field lost); dups=$(field duplicates); samples=$(field samples)
[[ "$summary" == *'"latency_us":{"p50":'*'"p99":'* && "$summary" == *'"clock_offset_us":'* ]] ||
  { echo "stream --json lacks latency_us {p50, p99} or clock_offset_us"; exit 1; }
# The cube samples at 1 kHz on its own clock: 1 % of margin, scaled. A loaded host can hold the
# simulated cube's thread off past its FIFO's 36 ms: the FIFO overflows, samples are lost on the
# cube (not on the link: lost stays 0), and the firmware reports it; then 5 %, scaled.
margin_pct=1
[[ "$summary" == *'FIFO overflow'* ]] && margin_pct=5
min_rate=$(awk -v s="$scale" -v p="$margin_pct" 'BEGIN { print 1000 - 10 * p * s }')
min_samples=$(awk -v s="$scale" -v p="$margin_pct" 'BEGIN { printf "%d", 3000 - 30 * p * s }')
awk -v r="$rate" -v m="$min_rate" 'BEGIN { exit !(r >= m) }' ||
  { echo "rate $rate Hz, expected 1000 (at least $min_rate)"; exit 1; }
[[ "$lost" == 0 && "$dups" == 0 ]] || { echo "lost $lost, duplicates $dups"; exit 1; }
(( samples >= min_samples )) || { echo "only $samples samples in 3 s (at least $min_samples)"; exit 1; }

# While one host streams, another is rejected (exit code 3). The owner streams until told to
# stop; the second host comes once the owner printed its first line (it is bound and streaming).
"$cubexr" stream --device "$id" --seconds 60 >"$dir/owner.log" 2>&1 &
owner=$!
wait_for_line "$dir/owner.log" 10000 '^ *[0-9]+\.[0-9] s ' ||
  { echo "the first host is not streaming:"; cat "$dir/owner.log"; exit 1; }
set +e
"$cubexr" stream --device "$id" --seconds 1 >/dev/null 2>"$dir/second.err"
rc=$?
set -e
kill -TERM "$owner"  # ends its stream cleanly: terminate, then the summary
set +e
wait "$owner"
owner_rc=$?
set -e
owner=
[[ $rc -eq 3 ]] || { echo "second host: exit $rc, expected 3 (bound to another host)"; cat "$dir/second.err"; exit 1; }
[[ $owner_rc -eq 0 ]] || { echo "first host: exit $owner_rc"; cat "$dir/owner.log"; exit 1; }
grep -q "IMU samples" "$dir/owner.log" || { echo "first host printed no summary:"; cat "$dir/owner.log"; exit 1; }
echo "second host rejected"
