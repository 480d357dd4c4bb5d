#!/bin/sh
# The checker of `make check-numbers` bites: tests/check_numbers on scratch markdown files whose
# commands are cheap (printf), what must pass passes and what must fail fails, naming the file, the
# line, the command, the quoted and the measured value. usage: tests/check_numbers_test.sh CHECKER
set -eu
checker=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
fail() { echo "FAIL: $*"; cat out.txt; exit 1; }
fence='```'

# Passes: timings differ or are left out or written as …, steps/s and seconds are masked, `...` skips
# lines, a trailing blank is ignored, an identical command runs once.
cat > pass.md <<MD
# Chapter
$fence console check
\$ printf 'episode 1  steps/s 12345\nnoise\nnoise\ntrained 512 steps in 1 updates, 0.25 s (rollout 0.01 s)\nresult env=X seed=1 env_steps=512 train_seconds=0.25 rollout_us_per_step=0.3 solved=1\n'
episode 1  steps/s 999
...
trained 512 steps in 1 updates, 9.99 s (rollout 1.00 s) 
result env=X seed=1 env_steps=512 train_seconds=… solved=1
\$ echo run >> count.txt; wc -l < count.txt
1
$fence
$fence console check
\$ echo run >> count.txt; wc -l < count.txt
1
$fence
MD
"$checker" pass.md > out.txt 2>&1 || fail "pass.md did not pass"
grep -q '3 quoted commands in 1 file(s), 2 run' out.txt || fail "the identical command did not run once"
grep -q 'wall time' out.txt || fail "no wall time"

# Fails: a quoted figure that differs, in a result line and in another line; more output than quoted;
# a command that exits non-zero. All are reported, and the exit status is 1.
cat > fail.md <<MD
# Chapter
$fence console check
\$ printf 'update 5: evaluation over 20 episodes, mean return 118.5\nresult env=X seed=1 env_steps=512 train_seconds=0.25 solved=1\n'
update 5: evaluation over 20 episodes, mean return 118.6
result env=X seed=1 env_steps=513 train_seconds=0.25 solved=1
\$ printf 'a\nb\n'
a
\$ false
$fence
MD
if "$checker" fail.md > out.txt 2>&1; then fail "fail.md passed"; fi
grep -q "fail.md:4: \`printf" out.txt || fail "the line of the first mismatch is not named"
grep -q 'quoted:   update 5: evaluation over 20 episodes, mean return 118.6' out.txt || fail "no quoted line"
grep -q 'measured: update 5: evaluation over 20 episodes, mean return 118.5' out.txt || fail "no measured line"
grep -q 'fail.md:5: ' out.txt || fail "the result line's mismatch is not named"
grep -q 'env_steps: quoted 513, measured 512' out.txt || fail "the key that differs is not named"
grep -q 'goes on for 1 more line' out.txt || fail "the extra output line is not reported"
grep -q '`false` exited with status 1' out.txt || fail "the failing command is not reported"
grep -q '4 mismatch(es)' out.txt || fail "not 4 mismatches"
# -j 2: two blocks at a time (the first block waits for the second one's file; one at a time, it would
# wait in vain and print nothing), each block's commands in order, an identical command still run once.
rm -f count.txt
cat > parallel.md <<MD
# Chapter
$fence console check
\$ for i in \$(seq 100); do [ -e second.flag ] && break; sleep 0.1; done; [ -e second.flag ] && echo together
together
\$ echo run >> count.txt; wc -l < count.txt
1
$fence
$fence console check
\$ touch second.flag; echo second
second
\$ echo run >> count.txt; wc -l < count.txt
1
$fence
MD
"$checker" -j 2 parallel.md > out.txt 2>&1 || fail "parallel.md did not pass with -j 2"
grep -q '4 quoted commands in 1 file(s), 3 run' out.txt || fail "the identical command did not run once with -j 2"
rm -f second.flag count.txt
# What is not a markdown file is a problem, not a pass of nothing, and a FIFO does not hang the
# checker (issue 20); no file at all is a usage error.
mkdir folder.md
mkfifo fifo.md
for f in folder.md fifo.md; do
  if timeout 10 "$checker" $f > out.txt 2>&1; then fail "$f was accepted"; fi
  grep -q "$f: not a regular file" out.txt || fail "$f: no reason given (or it hung)"
done
if "$checker" > out.txt 2>&1; then fail "no file at all passed"; fi
grep -q 'usage' out.txt || fail "no usage without a file"
if "$checker" -j 2 > out.txt 2>&1; then fail "-j 2 without a file passed"; fi
for j in 0 65 2x '' 4294967297 18446744073709551617; do
  if "$checker" -j "$j" pass.md > out.txt 2>&1; then fail "-j '$j' was accepted"; fi
  grep -q "from 1 to 64, not '$j'" out.txt || fail "-j '$j': no reason given"
done

# Huge lines get an answer, not a crash (issue 20: std::regex overflowed the stack): a quoted line
# of 70,000 characters that matches and one that does not, a line of 2,000 … against 100,000
# characters, a command printing 1 MB on one line, a fence line of 100,000 backticks; and the
# masking of timings, which no longer uses std::regex, still as it was.
long=$(head -c 70000 /dev/zero | tr '\0' 'a')
many=$(awk 'BEGIN { for (i = 0; i < 2000; i++) printf "\342\200\246"; }')
ticks=$(head -c 100000 /dev/zero | tr '\0' '`')
cat > huge.md <<MD
# Chapter
$fence console check
\$ printf '%s\n' $long
$long
\$ head -c 100000 /dev/zero | tr '\\0' 'c'; echo
$many
\$ printf 'x12.5.7 s and 3.25 GFLOP/s, 4 ms then 5 sx\n'
x12.… s and … GFLOP/s, … ms then 5 sx
$fence
MD
"$checker" huge.md > out.txt 2>&1 || fail "huge.md did not pass"
cat > huge_fail.md <<MD
# Chapter
$fence console check
\$ printf '%s\n' $long
${long}b
\$ head -c 1000000 /dev/zero | tr '\\0' 'b'; echo
b
$fence
$ticks
\$ not a check
$ticks
MD
if "$checker" huge_fail.md > out.txt 2>&1; then fail "huge_fail.md passed"; fi
grep -q '2 mismatch(es)' out.txt || fail "huge_fail.md: not 2 mismatches"
# A command that a signal ends: the signal is named (it said "exited with status -1", or 139).
cat > signal.md <<MD
# Chapter
$fence console check
\$ kill -SEGV \$\$
$fence
MD
if "$checker" signal.md > out.txt 2>&1; then fail "signal.md passed"; fi
grep -q 'signal 11, Segmentation fault' out.txt || fail "the signal is not named"
echo "check_numbers bites: ok"
