#!/bin/sh
# make bench's ceiling: build/bench_peak prints its vector width and a positive GFLOP/s; every
# timing command of make bench, bench-pendulum and bench-acrobot is given that figure as
# PEAK_GFLOPS; and tests/bench.sh and tests/bench_tanh_relu.sh, given it, print each GFLOP/s as a
# percentage of it (and, without it, as before). The programs are a fake that prints one result
# line, so that nothing trains.
# usage: tests/bench_peak_test.sh BENCH_PEAK SOURCE_DIR
set -eu
peak_program=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

line=$("$peak_program")
echo "$line"
echo "$line" | grep -Eq '^FP64 peak of this build \(separate multiply and add, (scalar|(128|256|512)-bit vectors), one core\): [0-9]+\.[0-9] GFLOP/s$' ||
  fail "not the peak's line: $line"
gflops=$(echo "$line" | awk '{ print $(NF - 1) }')
awk -v g="$gflops" 'BEGIN { exit !(g > 0 && g < 1e6) }' || fail "the peak is not a positive finite GFLOP/s: $gflops"

# The Makefile's own commands (make -n prints them without running them): each timing reads the
# peak that build/bench_peak wrote, and that expression, run on this line, gives its GFLOP/s.
make -s -n -C "$src" bench bench-pendulum bench-acrobot > "$work/commands" || fail "make -n bench failed"
grep -q '^\./build/bench_peak > build/bench_peak\.txt' "$work/commands" || fail "make bench does not run build/bench_peak"
timings=$(grep -c 'tests/bench[_a-z]*\.sh' "$work/commands")
[ "$timings" -eq 5 ] || fail "$timings timing commands in make -n bench bench-pendulum bench-acrobot, not 5"
with_peak=$(grep 'tests/bench[_a-z]*\.sh' "$work/commands" | sed 's| \./tests/bench.*||' | sort -u)
[ "$(echo "$with_peak" | wc -l)" -eq 1 ] || fail "the timing commands do not all start alike: $with_peak"
case "$with_peak" in PEAK_GFLOPS=*) ;; *) fail "a timing command is not given PEAK_GFLOPS: $with_peak" ;; esac
mkdir "$work/build" && echo "$line" > "$work/build/bench_peak.txt"
[ "$(cd "$work" && eval "$with_peak" && echo "$PEAK_GFLOPS")" = "$gflops" ] || fail "$with_peak does not read $gflops"

# 10000 flop per step in 1 us and 40000 per sample in 2 us: 10 and 20 GFLOP/s, of a peak of 50.
cat > "$work/program" << 'EOF'
#!/bin/sh
echo "result env=Fake-v0 seed=1 env_steps=1000 updates=2 train_seconds=0.5 solved=1 eval_episodes=1 eval_mean=1.0 eval_std=0.0 rollout_us_per_step=1.000 update_us_per_sample=2.000 flop_per_step=10000 flop_per_sample=40000"
EOF
chmod +x "$work/program"
PEAK_GFLOPS=50 bash "$src/tests/bench.sh" "$work/program" 1 2 > "$work/out"
grep -qF '10.0 GFLOP/s of 10000 flop in the networks (20% of the peak)' "$work/out" || fail "rollout: $(cat "$work/out")"
grep -qF '20.0 GFLOP/s of 40000 flop in the layers (40% of the peak)' "$work/out" || fail "update: $(cat "$work/out")"
bash "$src/tests/bench.sh" "$work/program" 1 2 > "$work/out"
grep -q 'of the peak' "$work/out" && fail "a peak printed without PEAK_GFLOPS: $(cat "$work/out")"
grep -qF '10.0 GFLOP/s of 10000 flop in the networks' "$work/out" || fail "rollout without a peak: $(cat "$work/out")"
PEAK_GFLOPS=50 bash "$src/tests/bench_tanh_relu.sh" "$work/program" "$work/program" 1 2 > "$work/out"
[ "$(grep -cF 'tanh 1.000 us per step (10.0 GFLOP/s, 20% of the peak), relu 1.000 (10.0, 20%)' "$work/out")" -eq 2 ] ||
  fail "tanh against relu, rollout: $(cat "$work/out")"
[ "$(grep -cF 'tanh 2.000 us per sample (20.0 GFLOP/s, 40% of the peak), relu 2.000 (20.0, 40%)' "$work/out")" -eq 2 ] ||
  fail "tanh against relu, update: $(cat "$work/out")"
echo "the peak's line, make bench's PEAK_GFLOPS, and each row's percentage of it"
