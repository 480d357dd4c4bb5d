#!/usr/bin/env bash
# make bench's last rows: a tanh network against the relu network of the same widths, on CartPole
# (CleanRL's 64-64 networks: tests/bench_cartpole_64.cpp) and on Pendulum (RLtools' 64-64:
# `--preset rltools-tanh` against `--preset rltools`). For each seed the two run one after the
# other, alternating which goes first; printed: the medians of the time per rollout step and per
# update sample, the GFLOP/s they are (the same flop count for both activations), and tanh's
# GFLOP/s as a fraction of relu's. With PEAK_GFLOPS=G in the environment (as in tests/bench.sh),
# each GFLOP/s is also a percentage of G.
# usage: tests/bench_tanh_relu.sh CARTPOLE_BENCH PENDULUM_PROGRAM SEED...
set -eu
cartpole=$1 pendulum=$2; shift 2
field() { tr ' ' '\n' | awk -F= -v k="$1" '$1 == k { print $2 }'; }
median() { sort -g | awk '{ a[NR] = $1 } END { print NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
report() {  # NAME TANH_COMMAND RELU_COMMAND (each without --seed)
  local name=$1 tanh_cmd=$2 relu_cmd=$3 i=0 tanh_lines="" relu_lines=""
  for seed in $seeds; do
    if [ $((i % 2)) -eq 0 ]; then
      tanh_lines+="$($tanh_cmd --seed "$seed" | tail -n 1)"$'\n'; relu_lines+="$($relu_cmd --seed "$seed" | tail -n 1)"$'\n'
    else
      relu_lines+="$($relu_cmd --seed "$seed" | tail -n 1)"$'\n'; tanh_lines+="$($tanh_cmd --seed "$seed" | tail -n 1)"$'\n'
    fi
    i=$((i + 1))
  done
  local ts tu rs ru sf uf
  ts=$(printf '%s' "$tanh_lines" | field rollout_us_per_step | median)
  tu=$(printf '%s' "$tanh_lines" | field update_us_per_sample | median)
  rs=$(printf '%s' "$relu_lines" | field rollout_us_per_step | median)
  ru=$(printf '%s' "$relu_lines" | field update_us_per_sample | median)
  sf=$(printf '%s' "$tanh_lines" | field flop_per_step | head -n 1)
  uf=$(printf '%s' "$tanh_lines" | field flop_per_sample | head -n 1)
  awk -v name="$name" -v ts="$ts" -v tu="$tu" -v rs="$rs" -v ru="$ru" -v sf="$sf" -v uf="$uf" -v n="$i" -v peak="${PEAK_GFLOPS:-}" '
  function of_peak(gflops, words) { return peak > 0 ? sprintf(gflops < peak / 10 ? ", %.1f%%%s" : ", %.0f%%%s", 100 * gflops / peak, words) : "" }
  BEGIN {
    printf "%s, tanh against relu (medians of %d seeds):\n", name, n
    printf "  rollout: tanh %.3f us per step (%.1f GFLOP/s%s), relu %.3f (%.1f%s): tanh at %.2fx relu'"'"'s GFLOP/s\n", ts, sf / ts / 1000, of_peak(sf / ts / 1000, " of the peak"), rs, sf / rs / 1000, of_peak(sf / rs / 1000, ""), rs / ts
    printf "  update:  tanh %.3f us per sample (%.1f GFLOP/s%s), relu %.3f (%.1f%s): tanh at %.2fx relu'"'"'s GFLOP/s\n", tu, uf / tu / 1000, of_peak(uf / tu / 1000, " of the peak"), ru, uf / ru / 1000, of_peak(uf / ru / 1000, ""), ru / tu
  }'
}
seeds="$*"
report "CartPole 64-64 (CleanRL's networks, 40 updates)" \
  "$cartpole --preset tanh --steps 20480 --no-early-stop --eval-episodes 1 --quiet" \
  "$cartpole --preset relu --steps 20480 --no-early-stop --eval-episodes 1 --quiet"
report "Pendulum 64-64 (RLtools' networks, 75 updates)" \
  "$pendulum --preset rltools-tanh --eval-episodes 1 --quiet" \
  "$pendulum --preset rltools --eval-episodes 1 --quiet"
