# make all        build the three programs, g++ alone, no dependency (what plain `make` does)
# make run        train PPO on CartPole-v1 and evaluate it
# make run-pendulum  the same on Pendulum-v1
# make run-acrobot   the same on Acrobot-v1
# make test       configure CMake in build/, build the tests, run them with CTest: the learner's suite (README.md: The tests)
# make gradcheck  every autograd op, a layer, the networks, the policies and the loss against central differences
# make bench      measure the FP64 peak, time the activations, CartPole (per step, per sample, to solve, seeds 1-5), tanh against relu
# make bench-pendulum  the same timings for ppo_pendulum, with its defaults and with --preset rltools
# make bench-acrobot   the same timings for ppo_acrobot
# make check-numbers   run again the commands README.md and tutorial/*.md quote in `console check` blocks, compare
# make exported-cartpole  train CartPole, --export its actor as a C header, drive the environment with it alone
# make clean      remove what the targets built
# make help       print this list
# make experiment-build  tutorial/experiment.sh's own: build its changed copy of a program as the program is built
# For the maintainers (below the banner further down; they need more than g++):
# make test-all   make test, then the maintainers' proof: SameNumbers, the fuzz corpora, check-numbers, the sanitizers, the page
# make figures    redraw tutorial/figures/ and the README's replays, then the three targets below (minutes)
# make seed-bands      ten seeds of each program drawn as a median and a band (tutorial/figures/*_seeds.svg)
# make tuning-bands    chapter 5's figures: ten seeds of each setting, side by side
# make figures-diagnose  chapter 10's dashboards of runs that go wrong
# make fuzz       fuzz the checkpoint loader, the command line, seed_band's curves and the markdown reader (libFuzzer: clang++)
# make web        compile both programs to WebAssembly for the page web/index.html (emscripten, node-acorn)
# make test-web   train on the page in headless Chromium and compare its result lines with the native programs'
# make bench-web  time to solve, seeds 1-5, in headless Chromium against native and 128-bit native

# Two jobs at a time unless told otherwise (make -j N): a clean build compiles its objects side by side.
ifeq ($(filter -j%,$(MAKEFLAGS)),)
MAKEFLAGS += -j2
endif
CXX      ?= g++
# -fno-trapping-math and -fno-math-errno let g++ vectorize the activations and Adam's sqrt (speed
# only: the results are the same without them).
WARNINGS ?= -Wall -Wextra -Wpedantic
CXXFLAGS ?= -std=c++17 -O3 -march=native -fno-trapping-math -fno-math-errno $(WARNINGS)
# What the results' sameness needs, whatever CXXFLAGS a user gives: never fuse a multiply and an
# add into one rounding (FMA), which compilers do or not depending on the CPU and the flags.
PPO_REQUIRED_FLAGS = -ffp-contract=off
SEEDS    ?= 1 2 3 4 5

.PHONY: all experiment-build exported-cartpole web test-web bench-web run run-pendulum run-acrobot test test-all gradcheck bench bench-pendulum bench-acrobot figures seed-bands tuning-bands figures-diagnose check-numbers fuzz clean help

all: ppo_cartpole ppo_pendulum ppo_acrobot

# A program is three kinds of object, so that changing a constant of ppo_cartpole.cpp recompiles
# that file alone, and that compiles almost nothing:
#  - build/ppo_tools.o: the plain functions of tools/ppo_tools.hpp (the command line, the files
#    and pictures a run writes), the same for every configuration, compiled once from
#    tools/ppo_tools.cpp (the one file that defines PPO_TOOLS_IMPLEMENTATION);
#  - build/prebuilt/*.o (examples/prebuilt/): the trainer of each program's shape (its networks,
#    environment and rollout size; every other constant is read at run time), and the presets,
#    which never depend on a program's configuration; each compiled once;
#  - the program's own file: its configuration, which it checks and hands to the prebuilt trainer
#    of its shape (or, if its shape is a new one, compiles its own).
# An earlier version of this Makefile precompiled the header into ppo.hpp.gch. g++ reads such a
# file instead of ppo.hpp whenever the flags match, even after ppo.hpp has changed: remove it.
$(shell rm -f ppo.hpp.gch)
PROGRAM_FLAGS = $(CXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. -pipe
# The tools do no arithmetic that takes time (they format text and bytes): -O0 compiles them fastest.
TOOLS_CXXFLAGS ?= -std=c++17 -O0 $(WARNINGS)
TOOLS_HEADER = tools/ppo_tools.hpp
# prebuilt.hpp includes examples/acrobot.hpp (AcrobotShape's environment), so whatever includes
# prebuilt.hpp is rebuilt when Acrobot changes.
PREBUILT_HEADER = examples/prebuilt/prebuilt.hpp examples/acrobot.hpp $(TOOLS_HEADER)

build/ppo_tools.o: tools/ppo_tools.cpp $(TOOLS_HEADER) ppo.hpp
	@mkdir -p build
	$(CXX) $(TOOLS_CXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. -pipe -c -o $@ tools/ppo_tools.cpp

# Each program's configuration is checked first: a constant that does not exist (a misspelling,
# CleanRL's name for one) stops the build, naming the nearest one (tools/check_config.sh).
CHECK_CONFIG = sh tools/check_config.sh

build/prebuilt/%.o: examples/prebuilt/%.cpp $(PREBUILT_HEADER) ppo.hpp tools/check_config.sh
	@mkdir -p build/prebuilt
	@$(CHECK_CONFIG) $<
	$(CXX) $(PROGRAM_FLAGS) -c -o $@ $<

# The tools last: where an inline function exists in several objects, the linker keeps the first.
CARTPOLE_OBJECTS = build/prebuilt/cartpole.o build/prebuilt/cartpole_cleanrl.o build/ppo_tools.o
PENDULUM_OBJECTS = build/prebuilt/pendulum.o build/prebuilt/pendulum_rltools.o build/prebuilt/pendulum_cleanrl.o build/ppo_tools.o
ACROBOT_OBJECTS = build/prebuilt/acrobot.o build/ppo_tools.o

# A program's own file is compiled apart from the link, so that a clean build compiles it beside
# the prebuilt objects (make runs two jobs at a time, below).
build/%.o: %.cpp ppo.hpp $(PREBUILT_HEADER) tools/check_config.sh
	@mkdir -p $(dir $@)
	@$(CHECK_CONFIG) $<
	$(CXX) $(PROGRAM_FLAGS) -c -o $@ $<

ppo_cartpole: build/ppo_cartpole.o $(CARTPOLE_OBJECTS)
	$(CXX) $(PROGRAM_FLAGS) -o $@ $^

ppo_pendulum: build/ppo_pendulum.o $(PENDULUM_OBJECTS)
	$(CXX) $(PROGRAM_FLAGS) -o $@ $^

# make run builds what it runs: the program's own file, the trainer of its shape and the tools, not
# its presets' trainers (each takes longer to compile than the defaults take to train). A preset
# whose object is built and up to date is linked in too; `make ppo_cartpole` builds them all, and
# a program linked without one says so when given that --preset.
# link_for_run PROGRAM,OBJECTS,PRESET_OBJECTS: link PROGRAM if it is missing or older than one of
# them (the tools' object last: the linker keeps an inline function's first copy, and the tools'
# is compiled at -O0).
link_for_run = objects="$(filter-out build/ppo_tools.o,$(2))"; \
  for o in $(3); do $(MAKE) --no-print-directory -q $$o 2>/dev/null && objects="$$objects $$o"; done; \
  objects="$$objects build/ppo_tools.o"; relink=no; [ -e $(1) ] || relink=yes; \
  for o in $$objects; do [ $$o -nt $(1) ] && relink=yes; done; \
  if [ $$relink = yes ]; then echo "$(CXX) $(PROGRAM_FLAGS) -o $(1) $$objects"; $(CXX) $(PROGRAM_FLAGS) -o $(1) $$objects; fi
CARTPOLE_PRESETS = build/prebuilt/cartpole_cleanrl.o
PENDULUM_PRESETS = build/prebuilt/pendulum_rltools.o build/prebuilt/pendulum_cleanrl.o

run: build/ppo_cartpole.o $(filter-out $(CARTPOLE_PRESETS),$(CARTPOLE_OBJECTS))
	@$(call link_for_run,ppo_cartpole,$^,$(CARTPOLE_PRESETS))
	./ppo_cartpole

run-pendulum: build/ppo_pendulum.o $(filter-out $(PENDULUM_PRESETS),$(PENDULUM_OBJECTS))
	@$(call link_for_run,ppo_pendulum,$^,$(PENDULUM_PRESETS))
	./ppo_pendulum

# tutorial/experiment.sh's changed copy of a program, built as the program is: EXPERIMENT_PROGRAM
# (ppo_cartpole, ppo_pendulum or ppo_acrobot) says whose objects it links.
OBJECTS_ppo_cartpole = $(CARTPOLE_OBJECTS)
OBJECTS_ppo_pendulum = $(PENDULUM_OBJECTS)
OBJECTS_ppo_acrobot = $(ACROBOT_OBJECTS)
# EXPERIMENT_SOURCE and EXPERIMENT_OUTPUT come in the environment and are read by the shell as
# "$$NAME": a path is data, whatever it holds (a space, a ';'), never part of the command.
experiment-build: $(PREBUILT_HEADER) $(OBJECTS_$(EXPERIMENT_PROGRAM))
	@$(CHECK_CONFIG) "$$EXPERIMENT_SOURCE"
	$(CXX) $(PROGRAM_FLAGS) -o "$$EXPERIMENT_OUTPUT" "$$EXPERIMENT_SOURCE" $(OBJECTS_$(EXPERIMENT_PROGRAM))

ppo_acrobot: build/examples/ppo_acrobot.o $(ACROBOT_OBJECTS)
	$(CXX) $(PROGRAM_FLAGS) -o $@ $^

run-acrobot: ppo_acrobot
	./ppo_acrobot

# The learner's suite: every piece against PyTorch and Gymnasium, the gradient checks, the
# tutorial's quotes, the presets, the refusals of bad input (README.md: The tests, with its time).
test:
	@echo "== make test: configure and build the tests in build/, then run them with CTest (README.md: The tests)"
	cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPPO_MAINTAINER_TESTS=OFF
	+cmake --build build
	cd build && ctest -j 2 --output-on-failure


# The gradient checks, a program to read as much as to run. At -O1 it builds in a few seconds; the
# required flags still apply.
GRADCHECK_CXXFLAGS ?= -std=c++17 -O1 $(WARNINGS)
examples/gradcheck: examples/gradcheck.cpp ppo.hpp tests/gradcheck.hpp
	$(CXX) $(GRADCHECK_CXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. -o $@ examples/gradcheck.cpp

gradcheck: examples/gradcheck
	./examples/gradcheck

build/bench_activate: tests/bench_activate.cpp ppo.hpp
	@mkdir -p build
	$(CXX) $(CXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. -o $@ tests/bench_activate.cpp

build/bench_cartpole_64: tests/bench_cartpole_64.cpp examples/prebuilt/cartpole_cleanrl.cpp $(PREBUILT_HEADER) ppo.hpp $(TOOLS_HEADER)
	@mkdir -p build
	$(CXX) $(CXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. -o $@ tests/bench_cartpole_64.cpp

# The ceiling of the timings below: one core's FP64 rate of separate multiplies and adds at the
# build's vector width (tests/bench_peak.cpp says why), built with the programs' flags. It runs
# first and its line is kept in build/bench_peak.txt; each timing's command then reads the GFLOP/s
# from it (PEAK_GFLOPS, the line's next-to-last field) and prints its own as a fraction of it.
build/bench_peak: tests/bench_peak.cpp
	@mkdir -p build
	$(CXX) $(PROGRAM_FLAGS) -o $@ tests/bench_peak.cpp
PEAK = ./build/bench_peak > build/bench_peak.txt && cat build/bench_peak.txt
WITH_PEAK = PEAK_GFLOPS=$$(awk '{ print $$(NF - 1) }' build/bench_peak.txt)

bench: ppo_cartpole ppo_pendulum build/bench_peak build/bench_activate build/bench_cartpole_64
	$(PEAK)
	./build/bench_activate
	$(WITH_PEAK) ./tests/bench.sh ./ppo_cartpole $(SEEDS)
	$(WITH_PEAK) ./tests/bench_tanh_relu.sh ./build/bench_cartpole_64 ./ppo_pendulum $(SEEDS)

bench-pendulum: ppo_pendulum build/bench_peak
	$(PEAK)
	$(WITH_PEAK) ./tests/bench.sh ./ppo_pendulum $(SEEDS)
	$(WITH_PEAK) ./tests/bench.sh ./ppo_pendulum $(SEEDS) -- --preset rltools --eval-episodes 1000

bench-acrobot: ppo_acrobot build/bench_peak
	$(PEAK)
	$(WITH_PEAK) ./tests/bench.sh ./ppo_acrobot $(SEEDS)

# The quoted figures, run again: tests/check_numbers.cpp says what a `console check` block is and how
# its lines are compared. Every command runs from here; CHECK_JOBS blocks at a time, each block's
# commands in order.
CHECK_MARKDOWN = README.md $(sort $(wildcard tutorial/*.md))
CHECK_JOBS ?= 2
tests/check_numbers: tests/check_numbers.cpp tests/markdown.hpp
	$(CXX) -std=c++17 -O1 -Wall -Wextra -Wpedantic -pthread -o $@ tests/check_numbers.cpp

check-numbers: tests/check_numbers ppo_cartpole ppo_pendulum ppo_acrobot
	./tests/check_numbers -j $(CHECK_JOBS) $(CHECK_MARKDOWN)

# --export's header at work (examples/exported_cartpole.cpp, tutorial chapter 4): the trained
# actor as C, driving CartPole with the physics alone.
exported-cartpole: ppo_cartpole
	@mkdir -p build
	./ppo_cartpole --seed 1 --quiet --export build/cartpole_policy.h
	$(CXX) $(PROGRAM_FLAGS) -Ibuild -o build/exported_cartpole examples/exported_cartpole.cpp
	./build/exported_cartpole

# The list above is this file's first lines: help prints them, so the two cannot differ
# (tests/tutorial_test.cpp checks that every target in .PHONY is in it).
help:
	@sed -n '/^#/!q; s/^# \{0,1\}//p' $(firstword $(MAKEFILE_LIST))

clean:
	rm -rf web/ppo_cartpole.js web/ppo_pendulum.js build build-asan ppo_cartpole ppo_pendulum ppo_acrobot ppo.hpp.gch examples/gradcheck examples/seed_band tests/check_numbers


# =================================================================================================
# For the maintainers: the tutorial's figures, the fuzzers and the page. A learner needs none of
# these; each needs more than g++ (minutes of training, clang++, emscripten, Chromium).
# =================================================================================================

# The maintainers' proof, after the learner's suite: the same numbers on every build and the fuzz
# corpora (CTest's `maintainer` label), every quoted figure run again, the suite again under the
# sanitizers, the page in headless Chromium. Each phase says what it does and how long it took.
# (LEARNER_SUITE_DONE=1 skips the first phase: .ci/run has just run make test.)
SANITIZER_FLAGS = -O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
test-all:
	@start=$$(date +%s); phase() { echo "== make test-all [$$1/5] $$2 (at $$(( $$(date +%s) - start )) s)"; }; \
	if [ -z "$(LEARNER_SUITE_DONE)" ]; then phase 1 "make test: the learner's suite"; $(MAKE) --no-print-directory test || exit 1; \
	else phase 1 "make test: done before (LEARNER_SUITE_DONE)"; fi; \
	phase 2 "SameNumbers' builds and the fuzz corpora, the maintainers' CTest tests (minutes)"; \
	cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPPO_MAINTAINER_TESTS=ON > /dev/null && cmake --build build -j 2 && \
	  (cd build && ctest -j 2 -L maintainer --output-on-failure) || exit 1; \
	cmake -S . -B build -DPPO_MAINTAINER_TESTS=OFF > /dev/null; \
	phase 3 "make check-numbers: every quoted figure run again (minutes; each command as it ends)"; \
	$(MAKE) --no-print-directory check-numbers || exit 1; \
	phase 4 "the suite built with -fsanitize=address,undefined in build-asan, and run (minutes)"; \
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DPPO_SAME_NUMBERS_TEST=OFF -DPPO_MAINTAINER_TESTS=ON \
	  -DCMAKE_CXX_FLAGS="$(SANITIZER_FLAGS)" > /dev/null && cmake --build build-asan -j 2 && \
	  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest -j 2 -E '^(StaticAssert|UseBlock)[.]' --output-on-failure) || exit 1; \
	phase 5 "make test-web: the page in headless Chromium (emscripten, Chromium, npm)"; \
	$(MAKE) --no-print-directory test-web || exit 1; \
	echo "== make test-all: every phase passed in $$(( $$(date +%s) - start )) s"

# A long target says what it does as it goes, on a terminal (stderr; not into a pipe, where
# make check-numbers compares what these targets print).
progress = @[ -t 2 ] && echo "== make $@: $(1)" >&2 || true

figures: ppo_cartpole ppo_pendulum
	$(call progress,CartPole's and Pendulum's figures of seed 1; the graphs; then seed-bands and tuning-bands and figures-diagnose (minutes))
	./ppo_cartpole --seed 1 --quiet --plot tutorial/figures/cartpole.svg --csv tutorial/figures/cartpole.csv \
	  --stats tutorial/figures/cartpole_stats.csv --dashboard tutorial/figures/cartpole_dashboard.svg \
	  --replay tutorial/figures/cartpole_replay.svg
	./ppo_pendulum --seed 1 --quiet --plot tutorial/figures/pendulum.svg --csv tutorial/figures/pendulum.csv \
	  --stats tutorial/figures/pendulum_stats.csv --dashboard tutorial/figures/pendulum_dashboard.svg \
	  --replay tutorial/figures/pendulum_replay.svg
	./ppo_cartpole --seed 1 --quiet --graph tutorial/figures/cartpole_graph.svg
	./ppo_cartpole --seed 1 --quiet --graph tutorial/figures/cartpole_graph_clipped.svg --graph-sample clipped
	$(MAKE) seed-bands
	$(MAKE) tuning-bands
	$(MAKE) figures-diagnose

# Ten seeds of each program, the whole budget given (no early stop, which would end each run at
# another point), drawn as the median and the interquartile band by examples/seed_band.cpp.
BAND_SEEDS = 1 2 3 4 5 6 7 8 9 10
examples/seed_band: examples/seed_band.cpp ppo.hpp $(TOOLS_HEADER)
	$(CXX) -std=c++17 -O1 $(PPO_REQUIRED_FLAGS) -I. -o $@ examples/seed_band.cpp
seed-bands: ppo_cartpole ppo_pendulum examples/seed_band
	$(call progress,ten seeds of CartPole for 100000 steps each; then ten of Pendulum for 200704)
	mkdir -p build/seeds
	for s in $(BAND_SEEDS); do ./ppo_cartpole --seed $$s --quiet --no-early-stop --steps 100000 --csv build/seeds/cartpole_$$s.csv || exit 1; done
	for s in $(BAND_SEEDS); do ./ppo_pendulum --seed $$s --quiet --no-early-stop --steps 200704 --csv build/seeds/pendulum_$$s.csv || exit 1; done
	examples/seed_band "PPO on CartPole-v1, seeds 1-10" 475 tutorial/figures/cartpole_seeds.svg $(BAND_SEEDS:%=build/seeds/cartpole_%.csv)
	examples/seed_band "PPO on Pendulum-v1, seeds 1-10" -200 tutorial/figures/pendulum_seeds.svg $(BAND_SEEDS:%=build/seeds/pendulum_%.csv)

# Chapter 5's tuning figures: 10 seeds of each setting, side by side, the same fixed budgets as
# seed-bands (a setting's early stop would end each run at another point). Each group's median and
# band at a quarter, half and all of the steps are printed (chapter 5 quotes them).
TUNING_CARTPOLE = --no-early-stop --steps 100000
TUNING_PENDULUM = --no-early-stop --steps 200704
define tuning_runs
	$(call progress,ten seeds of $(2) $(3))
	rm -rf build/tuning/$(1) && mkdir -p build/tuning/$(1) && \
	  CSV_DIR=build/tuning/$(1) SEEDS="$(BAND_SEEDS)" tutorial/experiment.sh $(2) $(3) -- $(4) > build/tuning/$(1).txt
endef
tuning-bands: examples/seed_band
	$(call tuning_runs,cp_lr1e-4,ppo_cartpole.cpp,learning_rate_actor=1e-4 learning_rate_critic=1e-4,$(TUNING_CARTPOLE))
	$(call tuning_runs,cp_default,ppo_cartpole.cpp,,$(TUNING_CARTPOLE))
	$(call tuning_runs,cp_lr1e-2,ppo_cartpole.cpp,learning_rate_actor=1e-2 learning_rate_critic=1e-2,$(TUNING_CARTPOLE))
	$(call tuning_runs,cp_clip0.02,ppo_cartpole.cpp,clip_range=0.02,$(TUNING_CARTPOLE))
	$(call tuning_runs,pd_default,ppo_pendulum.cpp,,$(TUNING_PENDULUM))
	$(call tuning_runs,pd_critic1e-3,ppo_pendulum.cpp,learning_rate_critic=1e-3,$(TUNING_PENDULUM))
	examples/seed_band "CartPole-v1: the learning rate (actor and critic), seeds 1-10" 475 tutorial/figures/tuning_cartpole_lr.svg \
	  --group "1e-4" $(BAND_SEEDS:%=build/tuning/cp_lr1e-4/seed_%.csv) \
	  --group "1e-3 (default)" $(BAND_SEEDS:%=build/tuning/cp_default/seed_%.csv) \
	  --group "1e-2" $(BAND_SEEDS:%=build/tuning/cp_lr1e-2/seed_%.csv)
	examples/seed_band "CartPole-v1: the clip range, seeds 1-10" 475 tutorial/figures/tuning_cartpole_clip.svg \
	  --group "clip_range 0.02" $(BAND_SEEDS:%=build/tuning/cp_clip0.02/seed_%.csv) \
	  --group "clip_range 0.2 (default)" $(BAND_SEEDS:%=build/tuning/cp_default/seed_%.csv)
	examples/seed_band "Pendulum-v1: the critic's learning rate, seeds 1-10" -200 tutorial/figures/tuning_pendulum_critic_lr.svg \
	  --group "learning_rate_critic 1e-3" $(BAND_SEEDS:%=build/tuning/pd_critic1e-3/seed_%.csv) \
	  --group "3e-3 (default)" $(BAND_SEEDS:%=build/tuning/pd_default/seed_%.csv)

# Chapter 10's dashboards of runs that go wrong, one run each (tutorial/10-when-it-does-not-learn.md
# runs the same commands into /tmp and compares the figures with these). Five of the six build a
# changed copy first, so this takes a few minutes.
TRUNCATION_AS_FAILURE = 's/= step.terminated;/= step.terminated || step.truncated;/'
figures-diagnose: ppo_cartpole
	$(call progress,six runs that go wrong; five build a changed copy first (minutes))
	SEEDS=1 tutorial/experiment.sh ppo_pendulum.cpp learning_rate_actor=1e-1 -- --steps 204800 --dashboard tutorial/figures/diag_lr.svg
	SEEDS=1 tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.01 -- --dashboard tutorial/figures/diag_clip.svg
	SEEDS=1 tutorial/experiment.sh ppo_pendulum.cpp initial_log_std=-2.5 -- --steps 102400 --dashboard tutorial/figures/diag_entropy.svg
	./ppo_cartpole --quiet --no-early-stop --dashboard tutorial/figures/diag_critic.svg
	SEEDS=1 tutorial/experiment.sh ppo_pendulum.cpp normalize_rewards=false normalize_observations=false -- --steps 102400 --dashboard tutorial/figures/diag_no_norm.svg
	SEEDS=1 tutorial/patched-experiment.sh $(TRUNCATION_AS_FAILURE) ppo_cartpole.cpp -- --no-early-stop --dashboard tutorial/figures/diag_truncation.svg

# libFuzzer, with the sanitizers, from a copy of the committed corpus (new inputs go to the copy;
# a crash is written to build/fuzz/TARGET/ as crash-*: add it to tests/fuzz/corpus/TARGET/, where
# CTest replays it from then on). Each target runs FUZZ_SECONDS.
FUZZ_SECONDS ?= 60
FUZZ_TARGETS = checkpoint command_line curve_csv markdown
fuzz:
	for t in $(FUZZ_TARGETS); do \
	  mkdir -p build/fuzz/$$t/corpus && cp -n tests/fuzz/corpus/$$t/* build/fuzz/$$t/corpus/ && \
	  clang++ -std=c++17 -O1 -g -ffp-contract=off -fsanitize=fuzzer,address,undefined -DPPO_LIBFUZZER -I. \
	    -o build/fuzz/fuzz_$$t tests/fuzz/fuzz_$$t.cpp && \
	  (cd build/fuzz/$$t && ../fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -timeout=10 -print_final_stats=1 corpus) || exit 1; \
	done

# The page (web/index.html) and the two programs compiled to WebAssembly, from the same sources,
# unchanged. em++ is emscripten's g++: the same C++ and the same header, compiled to WebAssembly,
# with its C library (printf, files in memory) written in JavaScript. Flags:
#  - PPO_REQUIRED_FLAGS as for every build (WebAssembly has no fused multiply-add anyway);
#  - -msimd128: WebAssembly's 128-bit vectors (two doubles);
#  - -O2, with the SLP vectorizer (which packs neighbouring statements into vectors) left on: it is
#    what vectorizes the layer kernels (ppo.hpp appendix E), whose fixed-size inner loops clang
#    unrolls completely before its loop vectorizer would see them; with -fno-slp-vectorize they ran
#    one double at a time (Pendulum's defaults trained about 1.5x slower under node). At -O2 the
#    numbers are the same as native (make test-web checks). Not -O3: there, with the SLP
#    vectorizer, Pendulum's defaults train differently from every other build (seen with this em++,
#    clang 14; -mllvm -opt-bisect-limit puts the change in the WebAssembly instruction selection
#    of Pendulum's Trainer::collect_rollout; not root-caused further).
#  - -fexceptions: the command line's parser reports a bad flag by a C++ exception, which
#    emscripten does not catch by default;
#  - -sSINGLE_FILE: the WebAssembly inside the .js file as base64 (one file per program, which a page
#    opened from a file can load; node 20 needs it too), -sALLOW_MEMORY_GROWTH, -sEXIT_RUNTIME (exit
#    codes and the last output under node; the worker learns the end from it);
#  - -lnodefs.js and web/program_pre.js: files written under node reach the disk.
# Debian's emscripten needs NODE_PATH=/usr/share/nodejs to find acorn (package node-acorn).
EMXX ?= em++
EMXXFLAGS ?= -std=c++17 -O2 -msimd128 -fno-trapping-math -fno-math-errno -Wall -Wextra -Wpedantic
EM_LINK_FLAGS = -fexceptions -sALLOW_MEMORY_GROWTH=1 -sSINGLE_FILE=1 -sEXIT_RUNTIME=1 -sEXPORTED_RUNTIME_METHODS=FS \
  -lnodefs.js --pre-js web/program_pre.js --extern-pre-js web/program_wrap_start.js --extern-post-js web/program_wrap_end.js
WEB_DEPS = Makefile ppo.hpp $(TOOLS_HEADER) web/program_pre.js web/program_wrap_start.js web/program_wrap_end.js
web: web/ppo_cartpole.js web/ppo_pendulum.js

# (Each program with its prebuilt trainers, its presets and the tools, in one command.)
WEB_CARTPOLE_SOURCES = ppo_cartpole.cpp tools/ppo_tools.cpp examples/prebuilt/cartpole.cpp examples/prebuilt/cartpole_cleanrl.cpp
WEB_PENDULUM_SOURCES = ppo_pendulum.cpp tools/ppo_tools.cpp examples/prebuilt/pendulum.cpp examples/prebuilt/pendulum_rltools.cpp examples/prebuilt/pendulum_cleanrl.cpp
web/ppo_cartpole.js: $(WEB_CARTPOLE_SOURCES) $(PREBUILT_HEADER) $(WEB_DEPS)
	NODE_PATH=/usr/share/nodejs $(EMXX) $(EMXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. $(EM_LINK_FLAGS) -o $@ $(WEB_CARTPOLE_SOURCES)

web/ppo_pendulum.js: $(WEB_PENDULUM_SOURCES) $(PREBUILT_HEADER) $(WEB_DEPS)
	NODE_PATH=/usr/share/nodejs $(EMXX) $(EMXXFLAGS) $(PPO_REQUIRED_FLAGS) -I. $(EM_LINK_FLAGS) -o $@ $(WEB_PENDULUM_SOURCES)

# playwright-core (npm; tests/web/package-lock.json pins it) drives Debian's Chromium, and
# downloads no browser. It is installed into build/web-test/.
build/web-test/node_modules/playwright-core/package.json: tests/web/package.json tests/web/package-lock.json
	mkdir -p build/web-test
	cp tests/web/package.json tests/web/package-lock.json build/web-test/
	cd build/web-test && npm ci --no-audit --no-fund --loglevel=error

test-web: web ppo_cartpole ppo_pendulum build/web-test/node_modules/playwright-core/package.json
	NODE_PATH=build/web-test/node_modules node tests/web/test_web.js

# bench-web compares the page also with native programs limited to 128-bit vectors, as
# WebAssembly's are (x86-64-v2: SSE4.2, two doubles a vector); each built whole, in one command.
NATIVE_128_FLAGS = -std=c++17 -O3 -march=x86-64-v2 -fno-trapping-math -fno-math-errno $(PPO_REQUIRED_FLAGS) -I.
build/x86-64-v2/ppo_cartpole: $(WEB_CARTPOLE_SOURCES) $(PREBUILT_HEADER) ppo.hpp
	@mkdir -p build/x86-64-v2
	$(CXX) $(NATIVE_128_FLAGS) -o $@ $(WEB_CARTPOLE_SOURCES)
build/x86-64-v2/ppo_pendulum: $(WEB_PENDULUM_SOURCES) $(PREBUILT_HEADER) ppo.hpp
	@mkdir -p build/x86-64-v2
	$(CXX) $(NATIVE_128_FLAGS) -o $@ $(WEB_PENDULUM_SOURCES)

bench-web: web ppo_cartpole ppo_pendulum build/x86-64-v2/ppo_cartpole build/x86-64-v2/ppo_pendulum build/web-test/node_modules/playwright-core/package.json
	NODE_PATH=build/web-test/node_modules node tests/web/bench_web.js $(SEEDS)
