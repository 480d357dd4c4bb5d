#!/usr/bin/env bash
# The update's two losses must agree to the last bit (ppo.hpp appendix C, check_the_two_losses_agree):
# a copy of ppo.hpp whose sample_loss_naive has the value loss changed, and whose sample_loss_fast
# has not, must stop training at its first minibatch with a sentence naming both; changed in both,
# it trains (tutorial chapter 6 runs that experiment).
# usage: tests/two_losses_test.sh PROJECT_DIR
set -u
cd "$1"
naive_only='s/square(value - returns)/square(value - tape.constant(batch.old_values[row]))/'
both="$naive_only; s/double error = value - returns;/double error = value - old_value;/"
out=$(VERBOSE=1 SEEDS=1 tutorial/patched-experiment.sh "$naive_only" ppo_cartpole.cpp clip_value_loss=false 2>&1)
if ! grep -q 'sample_loss_fast and sample_loss_naive (ppo.hpp section 9) give different losses' <<<"$out" || grep -q '^result' <<<"$out"; then
  echo "FAIL: a change to sample_loss_naive alone was not refused:"; echo "$out"; exit 1
fi
out=$(VERBOSE=1 SEEDS=1 tutorial/patched-experiment.sh "$both" ppo_cartpole.cpp clip_value_loss=false 2>&1)
if ! grep -q '^result env=CartPole-v1 seed=1 ' <<<"$out"; then
  echo "FAIL: the change made to both losses did not train:"; echo "$out"; exit 1
fi
echo "PASS: a change to one loss alone stops training; made to both, it trains"
