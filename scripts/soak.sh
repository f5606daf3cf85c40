#!/usr/bin/env bash
# soak.sh: run the multi-process (graph) tests N times while busy-loop processes compete for
# the cores, then print the failures per test. The load: LOAD processes (default 2, one per
# core here) spinning a Python loop at nice NICE (default 5) for the whole soak.
#
# usage: scripts/soak.sh [-n ROUNDS] [-l LOAD] [-N NICE] [-- pytest args]
#   ROUNDS  rounds of the graph tests (default 3)
#   pytest args default to: -m "graph and not slow" (the multi-process graph tests of the suite)
# exit status: 0 when every round passed, 1 otherwise.
set -uo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROUNDS=3 LOAD=2 NICE=5
while [ $# -gt 0 ]; do
  case "$1" in
    -n) ROUNDS=$2; shift 2 ;;
    -l) LOAD=$2; shift 2 ;;
    -N) NICE=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
ARGS=("$@")
[ ${#ARGS[@]} -gt 0 ] || ARGS=(-m "graph and not slow")

"$REPO/ros2_ws/fdsim" setup >/dev/null || exit 1
OUT=$(mktemp -d "${TMPDIR:-/tmp}/fd-soak.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; }
trap cleanup EXIT INT TERM
for _ in $(seq 1 "$LOAD"); do
  nice -n "$NICE" python3 -c 'while True: pass' & pids+=($!)
done
echo "soak: $ROUNDS rounds of: pytest ${ARGS[*]}; load: $LOAD busy loops at nice $NICE; logs in $OUT"
failed_rounds=0
for r in $(seq 1 "$ROUNDS"); do
  t0=$(date +%s)
  "$REPO/ros2_ws/fdsim" test -q -p no:randomly -rfE "${ARGS[@]}" > "$OUT/round-$r.log" 2>&1
  rc=$?
  summary=$(grep -E '^(=+ )?[0-9]+ (passed|failed)|no tests ran' "$OUT/round-$r.log" | tail -1)
  echo "round $r: exit $rc in $(( $(date +%s) - t0 )) s: $summary"
  [ $rc -eq 0 ] || failed_rounds=$((failed_rounds + 1))
done
echo "failures per test (over $ROUNDS rounds):"
fails=$(grep -hE '^(FAILED|ERROR) ' "$OUT"/round-*.log | sed -E 's/^(FAILED|ERROR) ([^ ]+).*/\2/' | sort | uniq -c | sort -rn)
if [ -n "$fails" ]; then echo "$fails"; else echo "  none"; fi
echo "soak: $((ROUNDS - failed_rounds)) of $ROUNDS rounds passed"
[ $failed_rounds -eq 0 ]
