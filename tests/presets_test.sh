#!/usr/bin/env bash
# A preset is the recipe it names, whatever a learner edits: each program is changed as
# tutorial/experiment.sh changes it (constants it lists and constants it inherits), and every
# preset of the changed program must print the same result line (timings removed) and save the
# same checkpoint, byte for byte, as the program `make` built. The changed program's own
# configuration must train differently (else the change proved nothing).
# usage: tests/presets_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make -s -C "$src" -j 2 ppo_cartpole ppo_pendulum
without_timings() { sed -E 's/ (train_seconds|rollout_us_per_step|update_us_per_sample)=[^ ]*//g'; }
failed=0
compare() {  # original changed label flags...
  local original=$1 changed=$2 label=$3; shift 3
  local a b
  a=$("$original" "$@" --quiet --save "$work/a.ckpt" | without_timings)
  b=$("$changed" "$@" --quiet --save "$work/b.ckpt" | without_timings)
  if [ "$a" = "$b" ] && cmp -s "$work/a.ckpt" "$work/b.ckpt"; then
    echo "same:      $label"
  else
    echo "DIFFERENT: $label"; echo "    made:    $a"; echo "    changed: $b"; failed=1
  fi
}
differs() {  # original changed label flags...: the configuration itself must have changed
  local original=$1 changed=$2 label=$3; shift 3
  if [ "$("$original" "$@" --quiet | without_timings)" = "$("$changed" "$@" --quiet | without_timings)" ]; then
    echo "UNCHANGED: $label (the change did not reach the program's configuration)"; failed=1
  else
    echo "changed:   $label"
  fi
}

BUILD_ONLY="$work/cartpole" "$src/tutorial/experiment.sh" ppo_cartpole.cpp \
  gamma=0.9 learning_rate_actor=5e-4 learning_rate_critic=5e-4 update_epochs=2 clip_range=0.1 orthogonal_init=true
differs "$src/ppo_cartpole" "$work/cartpole" "ppo_cartpole's configuration" --seed 1 --steps 4096
compare "$src/ppo_cartpole" "$work/cartpole" "ppo_cartpole --preset cleanrl" --preset cleanrl --seed 1 --steps 4096 --eval-episodes 5

BUILD_ONLY="$work/pendulum" "$src/tutorial/experiment.sh" ppo_pendulum.cpp \
  gamma=0.99 learning_rate_critic=1e-3 update_epochs=2 normalize_rewards=false value_coef=1.0 initial_log_std=0.5
differs "$src/ppo_pendulum" "$work/pendulum" "ppo_pendulum's configuration" --seed 1 --steps 8192
for preset in rltools rltools-tanh cleanrl; do
  compare "$src/ppo_pendulum" "$work/pendulum" "ppo_pendulum --preset $preset" --preset "$preset" --seed 2 --steps 8192 --eval-episodes 5
done
if [ "$failed" -ne 0 ]; then echo "a preset followed the program's configuration"; exit 1; fi
echo "every preset is the same whatever the programs' configurations say"
