#!/usr/bin/env bash
# tutorial/experiment.sh against a changed copy of ppo.hpp: one sed expression, applied to a copy
# in a temporary folder (the project's ppo.hpp stays as it is), then the copy's experiment.sh,
# which builds against the copy's ppo.hpp (with the copy's Makefile: the prebuilt trainers and the
# tools are compiled again from the changed header, which takes several seconds more). The
# expression is applied to the copy of examples/acrobot.hpp too, the environment that is not in
# ppo.hpp (tutorial chapter 9), so that Acrobot's physics can be changed the same way.
#
#   tutorial/patched-experiment.sh 'SED-EXPRESSION' PROGRAM NAME=VALUE... [-- FLAGS]
#   tutorial/patched-experiment.sh 's/= step.terminated;/= step.terminated || step.truncated;/' ppo_pendulum.cpp
#
# Exit 2 if the expression changed nothing in either file (a typo, or the code moved on), or if it
# would run a command or read or write a file (sed's e, r and w: --sandbox), or PROGRAM is none of
# the three.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
if [ $# -lt 2 ]; then echo "usage: tutorial/patched-experiment.sh 'SED-EXPRESSION' PROGRAM NAME=VALUE... [-- FLAGS]" >&2; exit 2; fi
expression=$1; program=$2; shift 2
# Checked before it names a path under the copy (../ would reach outside it).
case "$program" in
  ppo_cartpole.cpp|ppo_pendulum.cpp|examples/ppo_acrobot.cpp) ;;
  *) echo "patched-experiment.sh: '$program' is none of ppo_cartpole.cpp, ppo_pendulum.cpp, examples/ppo_acrobot.cpp" >&2; exit 2 ;;
esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/tutorial" "$work/tests" "$work/examples" "$work/$(dirname "$program")"
cp "$here/ppo.hpp" "$here/Makefile" "$work/"
cp -r "$here/examples/prebuilt" "$here/examples/acrobot.hpp" "$work/examples/"
cp -r "$here/tools" "$work/"
cp "$here/tutorial/experiment.sh" "$work/tutorial/experiment.sh"
cp "$here/tests/bench.sh" "$work/tests/bench.sh"
cp "$here/$program" "$work/$program"
if ! sed --sandbox -i -e "$expression" "$work/ppo.hpp" "$work/examples/acrobot.hpp"; then
  echo "patched-experiment.sh: sed did not take '$expression' (an expression that runs a command or reads or writes a file is refused)" >&2; exit 2
fi
if cmp -s "$here/ppo.hpp" "$work/ppo.hpp" && cmp -s "$here/examples/acrobot.hpp" "$work/examples/acrobot.hpp"; then
  echo "patched-experiment.sh: '$expression' changed nothing in ppo.hpp or examples/acrobot.hpp" >&2; exit 2
fi
# A patch may leave a parameter or a variable unused: the compiler's warnings about it are not the
# experiment's (WARNINGS=-w: the Makefile's flags without them).
WARNINGS=-w "$work/tutorial/experiment.sh" "$program" "$@"
