#!/bin/sh
# examples/seed_band computes what it prints: runs whose every episode has the same return, so that
# a run's "mean of its last 20 episodes" is known, and the median and quartiles over runs are
# numpy's (linear between order statistics). usage: tests/seed_band_test.sh SEED_BAND
set -eu
band=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
fail() { echo "FAIL: $*"; cat out.txt; exit 1; }
# run K: 40 episodes of 25 steps each (up to step 1000), every one with return K (or 100 + K for the b runs).
for k in 1 2 3 4; do
  awk -v k="$k" 'BEGIN { print "env_steps,episode,return"; for (e = 1; e <= 40; e++) printf "%d,%d,%d\n", 25 * e, e, k * 10 }' > a$k.csv
  awk -v k="$k" 'BEGIN { print "env_steps,episode,return"; for (e = 1; e <= 40; e++) printf "%d,%d,%d\n", 25 * e, e, 100 + k }' > b$k.csv
done
# One group: values 10, 20, 30, 40 -> quartiles 17.5, 25, 32.5 at every point.
"$band" "T" 30 one.svg a1.csv a2.csv a3.csv a4.csv > out.txt
grep -qx '4 seeds:  at 250 steps median 25.0 (17.5 to 32.5)  at 500 steps median 25.0 (17.5 to 32.5)  at 1000 steps median 25.0 (17.5 to 32.5)' out.txt \
  || fail "one group's median and quartiles"
grep -q '<polyline' one.svg || fail "no curve drawn"
# Two groups, labelled, each summarized on its own line and drawn in the legend.
"$band" "T" 30 two.svg --group "low <a>" a1.csv a2.csv a3.csv a4.csv --group high b1.csv b2.csv b3.csv > out.txt
grep -qx 'low <a>, 4 seeds:  at 250 steps median 25.0 (17.5 to 32.5)  at 500 steps median 25.0 (17.5 to 32.5)  at 1000 steps median 25.0 (17.5 to 32.5)' out.txt \
  || fail "first group"
grep -qx 'high, 3 seeds:  at 250 steps median 102.0 (101.5 to 102.5)  at 500 steps median 102.0 (101.5 to 102.5)  at 1000 steps median 102.0 (101.5 to 102.5)' out.txt \
  || fail "second group"
[ "$(grep -c '<polyline' two.svg)" = 2 ] || fail "two curves"
grep -q 'low &lt;a&gt;' two.svg || fail "the label, escaped, in the legend"
# Bad input: exit 2 and a message, nothing written.
if "$band" "T" thirty bad.svg a1.csv > out.txt 2>&1; then fail "a threshold that is no number was accepted"; fi
if "$band" "T" 30 bad.svg --group empty > out.txt 2>&1; then fail "a group without runs was accepted"; fi
[ ! -e bad.svg ] || fail "a refused command wrote its figure"
# OUT left out: the first run would be taken for OUT and replaced (issue 20). Refused, input kept.
cp a1.csv keep.csv
if "$band" "T" 30 keep.csv a2.csv a3.csv > out.txt 2>&1; then fail "an OUT that is not .svg was accepted"; fi
grep -q 'must end in .svg' out.txt || fail "no reason given for a non-.svg OUT"
cmp -s keep.csv a1.csv || fail "the input was changed"
if "$band" "T" 30 ./in.svg a1.csv in.svg > out.txt 2>&1; then fail "an OUT that is also an input was accepted"; fi
grep -q 'is also an input' out.txt || fail "no reason given for OUT among the inputs"
# Bad runs and thresholds: refused, naming the file and line; nothing written.
printf 'env_steps,episode,return\n25,1,nan\n' > nan.csv
printf 'env_steps,episode,return\n25,1,inf\n' > inf.csv
printf 'env_steps,episode,return\n25,1,1e308\n' > huge.csv
printf 'env_steps,episode,return\n50,1,3\n25,2,4\n' > back.csv
printf 'env_steps,episode,return\n25,1,three\n' > word.csv
printf 'env_steps,episode,return\n' > none.csv
for f in nan inf huge back word; do
  if "$band" "T" 30 bad.svg a1.csv $f.csv > out.txt 2>&1; then fail "the run $f.csv was accepted"; fi
  grep -q "$f.csv:2: \|$f.csv:3: " out.txt || fail "$f.csv: no file and line in the message"
done
if "$band" "T" 30 bad.svg none.csv > out.txt 2>&1; then fail "a run without episodes was accepted"; fi
grep -q 'none.csv: no episodes' out.txt || fail "none.csv"
if "$band" "T" 30 bad.svg missing.csv > out.txt 2>&1; then fail "a missing run was accepted"; fi
grep -q 'missing.csv: no such file' out.txt || fail "missing.csv said: $(cat out.txt)"
mkdir folder.csv
if "$band" "T" 30 bad.svg folder.csv > out.txt 2>&1; then fail "a folder was accepted"; fi
grep -q 'folder.csv: not a regular file' out.txt || fail "folder.csv"
mkfifo fifo.csv
if timeout 10 "$band" "T" 30 bad.svg fifo.csv > out.txt 2>&1; then fail "a FIFO was accepted"; fi
grep -q 'fifo.csv: not a regular file' out.txt || fail "fifo.csv (hung, or said: $(cat out.txt))"
for t in nan 1e999 '' inf; do
  if "$band" "T" "$t" bad.svg a1.csv > out.txt 2>&1; then fail "the threshold '$t' was accepted"; fi
done
# Counts a double cannot hold exactly (above 2^53) are refused, naming the limit: they were read as
# 2^63 - 1 and printed as negative counts (issue 20). 2^53 itself is read and printed as it is.
limit=$((1 << 53))
for steps in $((limit + 1)) 9223372036854775807 9223372036854775808 99999999999999999999; do
  printf 'env_steps,episode,return\n25,1,3\n%s,2,4\n' "$steps" > big.csv
  if "$band" "T" 30 bad.svg big.csv > out.txt 2>&1; then fail "env_steps $steps was accepted"; fi
  grep -q "big.csv:3: .*above 2^53 = $limit" out.txt || fail "env_steps $steps: no limit named"
done
[ ! -e bad.svg ] || fail "a refused command wrote its figure"
printf 'env_steps,episode,return\n25,1,3\n%s,2,4\n' "$limit" > exact.csv
"$band" "T" 30 exact.svg exact.csv > out.txt
grep -q "at $((limit / 4)) steps median 3.0 .* at $limit steps median 3.5 " out.txt || fail "2^53 steps"
grep -q "$limit environment steps" exact.svg || fail "2^53 steps in the figure"
if grep -q -- '-[0-9]* \(environment \)\{0,1\}steps' out.txt exact.svg; then fail "a negative count printed"; fi
echo "seed_band: all checks passed"
