#!/usr/bin/env bash
# Runs the fuzz harnesses for a bounded time each (./run.sh test builds them in build-asan and
# runs this); exits 1 when one finds a crash, a hang, a leak, a memory blow-up or a broken
# invariant, and shows its report and the input (saved as build-asan/fuzz-out/<target>/crash-*).
#   tests/fuzz/run.sh [SECONDS [TARGET...]]    default: 25 s each, every target
# Targets: read_obj read_off read_ply read_stl intake segmentation voxelize transfer (libFuzzer,
# C++) and lights_json (atheris, Python).  libFuzzer's own flags may follow in FUZZ_FLAGS.
# FUZZ_JOBS: how many targets run at once (default the core count).
# FUZZ_SEED: the mutations' seed.  By default a fixed one (CI's): each target then starts from
# the committed corpus alone and mutates in the same order on every run, so the verdict depends
# on the code, not on chance (a faster machine only goes further along the same sequence).
# FUZZ_SEED=random explores: a new seed each run (printed), and the inputs found by earlier
# random runs are kept and fuzzed on from.  FUZZ_SEED=N runs seed N from the corpus alone.
# FUZZ_TIMEOUT: seconds of wall clock after which one input is a hang (default 10; transfer 3x).
# New inputs go to build-asan/fuzz-out/<target>/new/ (not into the committed corpus), a failing
# one to build-asan/fuzz-out/<target>/crash-* (or timeout-*, leak-*, oom-*).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${LIGHT_TRANSFER_BUILD:-$root/build}-asan"
seconds="${1:-25}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] ||
  targets=(read_obj read_off read_ply read_stl intake segmentation voxelize transfer lights_json)
out="$build/fuzz-out"
seed="${FUZZ_SEED:-1}"
[ "$seed" = random ] || [[ "$seed" =~ ^[0-9]+$ && "$seed" -gt 0 ]] ||
  { echo "fuzz: FUZZ_SEED must be a positive integer or 'random' (got '$seed')" >&2; exit 2; }
[[ "${FUZZ_TIMEOUT:-10}" =~ ^[0-9]+$ && "${FUZZ_TIMEOUT:-10}" -gt 0 ]] ||
  { echo "fuzz: FUZZ_TIMEOUT must be a positive number of seconds (got '$FUZZ_TIMEOUT')" >&2; exit 2; }
targets_done=()
fuzz_target() {  # target: fuzzes it; its report goes to stderr; returns 1 on a finding
  local target="$1" failed=0 corpus hang flags cmd start ok used runs
  # A fixed seed fuzzes from the committed corpus only: the same run as CI's.
  [ "$seed" = random ] || rm -rf "$out/$target/new"
  mkdir -p "$out/$target/new"
  corpus="$root/tests/fuzz/corpus/$target"
  # -timeout: one input running longer (wall clock) is a hang; -rss_limit_mb / -malloc_limit_mb:
  # a blow-up.  -seed=0 is libFuzzer's random seed.  A whole transfer is the heaviest input (CI's
  # idle run: its 12 seeds and 4 more in 17 s; here, at load 11 on the 2 cores and nice 15, one
  # seed took 48 s): its bound is 3 x FUZZ_TIMEOUT (default 10 s; raise it on a loaded machine).
  hang="${FUZZ_TIMEOUT:-10}"
  [ "$target" != transfer ] || hang=$((3 * hang))
  flags=(-max_total_time="$seconds" -timeout="$hang" -rss_limit_mb=2560 -malloc_limit_mb=2048
         -seed="$([ "$seed" = random ] && echo 0 || echo "$seed")"
         -artifact_prefix="$out/$target/" -print_final_stats=1 ${FUZZ_FLAGS:-})
  if [ "$target" = lights_json ]; then
    cmd=(python3 "$root/tests/fuzz/fuzz_lights_json.py" -dict="$root/tests/fuzz/lights_json.dict")
  else
    cmd=("$build/tests/fuzz/fuzz_$target")
    [ -x "${cmd[0]}" ] || { echo "fuzz: ${cmd[0]} is not built (./run.sh test builds it)" >&2; exit 1; }
  fi
  start=$(date +%s)
  if "${cmd[@]}" "${flags[@]}" "$out/$target/new" "$corpus" >"$out/$target.log" 2>&1; then
    ok=1
  else
    ok=0
  fi
  used=$(sed -n 's/^INFO: Seed: *//p' "$out/$target.log" | head -1)
  if [ $ok = 1 ]; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/$target.log" | tail -1)
    echo "fuzz: $target: ${runs:-?} inputs in $(( $(date +%s) - start )) s (seed ${used:-?})," \
      "nothing found" >&2
  else
    failed=1
    echo "fuzz: $target FOUND A PROBLEM, seed ${used:-?} (log: $out/$target.log; run" \
      "${cmd[*]} on the input file named below to replay it):" >&2
    grep -v '^INFO: Instrumenting' "$out/$target.log" | tail -60 >&2
  fi
  return $failed
}

# Two targets at a time (FUZZ_JOBS, default the core count; each libFuzzer run is one thread):
# each one's lines are printed when it ends, in the targets' order.
jobs="${FUZZ_JOBS:-$(nproc)}"
status=0
pids=()
for target in "${targets[@]}"; do
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || status=1
    cat "$out/${targets_done[0]}.report" >&2
    pids=("${pids[@]:1}")
    targets_done=("${targets_done[@]:1}")
  fi
  mkdir -p "$out"
  fuzz_target "$target" 2>"$out/$target.report" &
  pids+=($!)
  targets_done+=("$target")
done
for i in "${!pids[@]}"; do
  wait "${pids[$i]}" || status=1
  cat "$out/${targets_done[$i]}.report" >&2
done
exit $status
