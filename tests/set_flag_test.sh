#!/usr/bin/env bash
# --set NAME=VALUE is the program rebuilt with that constant: for several constants of each
# program, and for a preset, the run with --set must print the same result line (timings removed),
# write the same curve and save the same checkpoint, byte for byte, as the copy that
# tutorial/experiment.sh builds with the constants changed (for the preset, a copy of its file
# changed the same way). And the run must differ from the program's own (else --set did nothing).
# usage: tests/set_flag_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make -s -C "$src" -j 2 ppo_cartpole ppo_pendulum ppo_acrobot
without_timings() { sed -E 's/ (train_seconds|rollout_us_per_step|update_us_per_sample)=[^ ]*//g'; }
failed=0
# same LABEL REBUILT "SETTINGS" PROGRAM FLAGS...: PROGRAM with --set for each of SETTINGS against REBUILT
same() {
  local label=$1 rebuilt=$2 settings=$3 program=$4; shift 4
  local set_flags=() a b own
  for s in $settings; do set_flags+=(--set "$s"); done
  a=$("$rebuilt" "$@" --quiet --save "$work/a.ckpt" --csv "$work/a.csv" | without_timings)
  b=$("$program" "$@" "${set_flags[@]}" --quiet --save "$work/b.ckpt" --csv "$work/b.csv" | without_timings)
  own=$("$program" "$@" --quiet | without_timings)
  if [ "$a" != "$b" ] || ! cmp -s "$work/a.ckpt" "$work/b.ckpt" || ! cmp -s "$work/a.csv" "$work/b.csv"; then
    echo "DIFFERENT: $label"; echo "    rebuilt: $a"; echo "    --set:   $b"; failed=1
  elif [ "$own" = "$b" ]; then
    echo "UNCHANGED: $label (--set $settings trains as the program's own configuration)"; failed=1
  else
    echo "same:      $label"
  fi
}
# rebuild PROGRAM.cpp OUTPUT SETTINGS...: the copy experiment.sh builds
rebuild() { local program=$1 output=$2; shift 2; BUILD_ONLY="$output" "$src/tutorial/experiment.sh" "$program" "$@"; }

s="clip_range=0.1 gamma=0.98 update_epochs=2 entropy_coef=0 anneal_lr=false learning_rate_actor=1.3e-3"
rebuild ppo_cartpole.cpp "$work/cartpole" $s
same "ppo_cartpole --set $s" "$work/cartpole" "$s" "$src/ppo_cartpole" --seed 3 --steps 4096 --eval-episodes 5

s="normalize_observations=false initial_log_std=-0.5 max_grad_norm=1 num_minibatches=8 scale_actions=true"
rebuild ppo_pendulum.cpp "$work/pendulum" $s
same "ppo_pendulum --set $s" "$work/pendulum" "$s" "$src/ppo_pendulum" --seed 2 --steps 8192 --eval-episodes 3

s="total_steps=6000 gae_lambda=0.9 value_coef=1 orthogonal_init=true early_stop=false"
rebuild examples/ppo_acrobot.cpp "$work/acrobot" $s
same "ppo_acrobot --set $s" "$work/acrobot" "$s" "$src/ppo_acrobot" --seed 1 --eval-episodes 3

# A preset: its own file, changed as experiment.sh changes a program (a line at the end of its
# configuration's struct), and built with a main of its own.
s="clip_range=0.3 entropy_coef=0.001 gae_lambda=0.9"
cp "$src/examples/prebuilt/pendulum_rltools.cpp" "$work/preset.cpp"
for change in $s; do
  awk -v line="    static constexpr double ${change%%=*} = ${change#*=};" \
    '!done && /^};/ { print line; done = 1 } { print }' "$work/preset.cpp" > "$work/changed.cpp"
  mv "$work/changed.cpp" "$work/preset.cpp"
done
sed -i -e 's/presets::pendulum_rltools(/changed_rltools(/' -e '/presets::pendulum_rltools_tanh(/d' "$work/preset.cpp"
echo 'int main(int argc, char** argv) { return changed_rltools(ppo::parse_options(argc, argv, {"rltools"})); }' >> "$work/preset.cpp"
env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$src" experiment-build EXPERIMENT_PROGRAM=ppo_pendulum \
  EXPERIMENT_SOURCE="$work/preset.cpp" EXPERIMENT_OUTPUT="$work/preset"
same "ppo_pendulum --preset rltools --set $s" "$work/preset" "$s" "$src/ppo_pendulum" --preset rltools --seed 4 --steps 8192 --eval-episodes 3

if [ "$failed" -ne 0 ]; then echo "--set did not give the rebuilt program's run"; exit 1; fi
echo "--set gives, bit for bit, the run of the program rebuilt with the constant"
