#!/usr/bin/env bash
# make bench / make bench-pendulum: train once per seed with the program's defaults and print the
# time per rollout step, the time per update sample (each with the GFLOP/s it achieves, counted from
# the layer sizes: a multiply and an add per weight), and the median time and steps to solve.
# usage: tests/bench.sh PROGRAM SEED... [-- EXTRA FLAGS]
# Wall times on a shared machine are noisy: read the medians, and run it more than once.
# With CSV_DIR=DIR in the environment, each seed's run also writes its training curve to
# DIR/seed_SEED.csv (`--csv`), for examples/seed_band.
# With PEAK_GFLOPS=G in the environment (make bench measures it: tests/bench_peak.cpp), each
# GFLOP/s is also printed as a percentage of G, the core's peak for the layers' kind of arithmetic.
set -eu
program=$1; shift
seeds=(); extra=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; extra=("$@"); break; fi
  seeds+=("$1"); shift
done
lines=()
for seed in "${seeds[@]}"; do
  csv=(); [ -n "${CSV_DIR:-}" ] && csv=(--csv "$CSV_DIR/seed_$seed.csv")
  status=0
  output=$("$program" --seed "$seed" --quiet ${csv[@]+"${csv[@]}"} ${extra[@]+"${extra[@]}"}) || status=$?
  line=$(printf '%s\n' "$output" | tail -n 1)
  # A run that diverged still prints its result line (and exits 1), and counts; one with no result
  # line (a refused flag, a crash) ends this with its status instead of medians of nothing.
  if [ "${line#result }" = "$line" ]; then
    echo "tests/bench.sh: $program --seed $seed failed (exit status $status) and printed no result line${line:+ (its last line: $line)}" >&2
    exit $(( status != 0 ? status : 1 ))
  fi
  echo "$line"
  lines+=("$line")
done
printf '%s\n' "${lines[@]}" | awk -v peak="${PEAK_GFLOPS:-}" '
  function val(key,   i, kv) { for (i = 1; i <= NF; i++) { split($i, kv, "="); if (kv[1] == key) return kv[2] } return "" }
  # " (N% of the peak)" after a GFLOP/s (with a decimal below 10%), or nothing without a peak.
  function of_peak(gflops) { return peak > 0 ? sprintf(gflops < peak / 10 ? " (%.1f%% of the peak)" : " (%.0f%% of the peak)", 100 * gflops / peak) : "" }
  function median(a, n,   i, j, t) {
    for (i = 2; i <= n; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  { n++; secs[n] = val("train_seconds"); steps[n] = val("env_steps"); step_us[n] = val("rollout_us_per_step");
    sample_us[n] = val("update_us_per_sample"); solved += val("solved"); env = val("env");
    step_flop = val("flop_per_step"); sample_flop = val("flop_per_sample");
    ret[n] = val("eval_mean"); ret_sum += val("eval_mean") }
  END {
    printf "\n%s over %d seeds (medians; wall times vary on a shared machine):\n", env, n
    su = median(step_us, n); uu = median(sample_us, n)
    printf "  rollout:  %.3f us per environment step (acting, stepping, storing): %.1f GFLOP/s of %d flop in the networks%s\n", su, step_flop / su / 1000, step_flop, of_peak(step_flop / su / 1000)
    printf "  update:   %.3f us per sample through the loss, its gradient and Adam: %.1f GFLOP/s of %d flop in the layers%s\n", uu, sample_flop / uu / 1000, sample_flop, of_peak(sample_flop / uu / 1000)
    m = median(steps, n)  # an even number of seeds can give a half
    printf "  training: %.2f s and " (m == int(m) ? "%d" : "%.1f") " environment steps (median), until solved or the budget ran out\n", median(secs, n), m
    printf "  final evaluation: %d of %d seeds solved; mean return median %.1f, mean %.1f\n", solved, n, median(ret, n), ret_sum / n
  }'
