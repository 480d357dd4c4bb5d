#!/usr/bin/env bash
# tutorial/experiment.sh against a patched copy of ppo.hpp: copy the header (and what experiment.sh
# needs) to a temporary folder, apply one sed expression to the copy's ppo.hpp, run experiment.sh
# there. Nothing in the project changes.
#
#   tutorial/patched-experiment.sh 'SED-EXPRESSION' PROGRAM NAME=VALUE... [-- FLAGS]
#   tutorial/patched-experiment.sh 's/square(value - batch.returns\[row\])/square(value - batch.old_values[row])/' \
#       ppo_cartpole.cpp clip_value_loss=false
#
# The expression must change the header: if the copy is unchanged (the line it looks for moved or
# was reworded), it stops with an error instead of measuring the unpatched code.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
expression=$1; program=$2; shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/tutorial" "$work/tests" "$work/$(dirname "$program")"
cp "$here/ppo.hpp" "$work/ppo.hpp"
cp "$here/tutorial/experiment.sh" "$work/tutorial/"
cp "$here/tests/bench.sh" "$work/tests/"
cp "$here/$program" "$work/$program"
sed -i "$expression" "$work/ppo.hpp"
if cmp -s "$here/ppo.hpp" "$work/ppo.hpp"; then
  echo "patched-experiment.sh: the expression changed nothing in ppo.hpp: $expression" >&2; exit 2
fi
"$work/tutorial/experiment.sh" "$program" "$@"
