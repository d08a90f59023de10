#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs the libFuzzer target for a set time and prints its figures: executions, time,
# coverage of the library (edges), corpus, crashes. Exits non-zero on any crash.
# Usage: run_fuzz.sh BINARY SECONDS WORKDIR SEED_CORPUS
set -uo pipefail
bin=$1 seconds=$2 work=$3 seeds=$4
mkdir -p "$work/corpus" "$work/artifacts"
mkdir -p "$work/artifacts/old"; find "$work/artifacts" -maxdepth 1 -type f -exec mv {} "$work/artifacts/old/" \;
log=$work/fuzz.log
start=$(date +%s)
# FUZZ_RUNS set: a fixed number of executions from FUZZ_SEED (default 1) instead of a time
# limit, so the run is the same every time (CI must not pass or fail by luck). A fixed seed
# alone is not enough: two runs parted after a few hundred inputs, for two reasons.
# - Comparison tracing (-use_cmp) feeds compared values into the mutation dictionary,
#   pointers among them, and those move with ASLR and the environment's size.
# - Coverage counters are plain increments, and two build threads running the same code lose
#   some at random; SIGHTLINE_FUZZ_SERIAL builds every tree on one thread.
# With both off, three runs gave the same corpus file for file. `make fuzz` keeps both on.
limit=(-max_total_time="$seconds")
if [ -n "${FUZZ_RUNS:-}" ]; then
  limit=(-runs="$FUZZ_RUNS" -seed="${FUZZ_SEED:-1}" -use_cmp=0)
  export SIGHTLINE_FUZZ_SERIAL=1
fi
# Leak detection stays on: a tree leaked on an error path is a bug too.
"$bin" "${limit[@]}" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 -max_len=2048 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" "$seeds" >"$log" 2>&1
rc=$?
elapsed=$(( $(date +%s) - start ))

stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
executions=$(stat number_of_executed_units)
per_second=$(stat average_exec_per_sec)
edges_total=$(sed -n 's/.*Loaded 1 modules *(\([0-9]*\) inline 8-bit counters).*/\1/p' "$log" | head -1)
last_status=$(grep -E '^#[0-9]+' "$log" | tail -1)
coverage=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' <<<"$last_status")
features=$(sed -n 's/.* ft: \([0-9]*\) .*/\1/p' <<<"$last_status")
corpus=$(ls "$work/corpus" | wc -l)
crashes=$(find "$work/artifacts" -maxdepth 1 -type f | wc -l)

echo "fuzz: $bin, ${FUZZ_RUNS:+$FUZZ_RUNS runs from seed ${FUZZ_SEED:-1}, }$seconds s requested"
echo "  executions:  ${executions:-0} (${per_second:-0}/s) in ${elapsed} s"
echo "  coverage:    ${coverage:-0} of ${edges_total:-?} library edges, ${features:-0} features"
echo "  corpus:      $corpus units in $work/corpus (seeds: $seeds)"
echo "  crashes:     $crashes"
grep '^sightline-fuzz:' "$log" | tail -1 | sed 's/^/  /'
if [ "$crashes" -ne 0 ] || [ "$rc" -ne 0 ]; then
  echo "fuzz: FAILED (exit $rc); the report, from $log:"
  grep -n -m1 -E 'sightline-fuzz FAILURE|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error' "$log" |
    cut -d: -f1 | { read -r line; sed -n "${line:-1},+40p" "$log"; }
  echo "artifacts: $(find "$work/artifacts" -maxdepth 1 -type f | tr '\n' ' ')"
  echo "replay one with: $bin ARTIFACT"
  exit 1
fi
