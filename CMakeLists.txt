# The same targets as the Makefile, for CMake users; the tests run under CTest.
#   cmake -S . -B build && cmake --build build && (cd build && ctest --output-on-failure)
# And ppo.hpp as a package for an outside project (README.md: Use it from CMake): the INTERFACE
# target ppo::ppo, by add_subdirectory, FetchContent, or find_package(ppo CONFIG) after
# `cmake --install`. An outside project builds nothing else of this file.
cmake_minimum_required(VERSION 3.18)
project(ppo VERSION 1.0.0 LANGUAGES CXX)

# ---- ppo::ppo: the header, C++17, and what its numbers need ------------------------------------
# -ffp-contract=off is a usage requirement: without it a compiler may fuse a multiply and an add
# into one rounding (FMA) on a CPU that has it, and the same seed would train another agent.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
add_library(ppo INTERFACE)
add_library(ppo::ppo ALIAS ppo)
target_include_directories(ppo INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(ppo INTERFACE cxx_std_17)
target_compile_options(ppo INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>:-ffp-contract=off>)
install(FILES ppo.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ppo EXPORT ppoTargets)
install(EXPORT ppoTargets NAMESPACE ppo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ppo)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/ppoConfig.cmake "include(\"\${CMAKE_CURRENT_LIST_DIR}/ppoTargets.cmake\")\n")
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ppoConfigVersion.cmake COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ppoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ppoConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ppo)

# ---- the project's own programs and tests: only when this is the project being built -----------
if(NOT CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  return()  # an outside project's add_subdirectory or FetchContent: ppo::ppo alone
endif()
option(PPO_BUILD_TESTS "build the tests (GoogleTest) and run them under CTest" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# FP exceptions are never trapped here; saying so lets g++ vectorize the loops of activate() in
# ppo.hpp (comparisons inside a loop).
add_compile_options(-fno-trapping-math)
# sqrt need not set errno (its argument here is never negative): lets Adam's loop vectorize.
add_compile_options(-fno-math-errno)
# The same numbers on every machine: never fuse a multiply and an add into one rounding (FMA).
add_compile_options(-ffp-contract=off)

# The programs, as the Makefile builds them: the tools' plain functions (tools/ppo_tools.cpp) in one
# library, the trainers of the programs' shapes and the presets (examples/prebuilt/) in another.
add_library(ppo_tools STATIC tools/ppo_tools.cpp)
target_include_directories(ppo_tools PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ppo_tools PUBLIC ppo::ppo)
file(GLOB PPO_PREBUILT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/examples/prebuilt/*.cpp)
add_library(ppo_prebuilt OBJECT ${PPO_PREBUILT_SOURCES})
target_include_directories(ppo_prebuilt PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ppo_prebuilt PUBLIC ppo_tools)
add_executable(ppo_cartpole ppo_cartpole.cpp)
add_executable(ppo_pendulum ppo_pendulum.cpp)
add_executable(ppo_acrobot examples/ppo_acrobot.cpp)
foreach(program ppo_cartpole ppo_pendulum ppo_acrobot)
  target_link_libraries(${program} PRIVATE ppo_prebuilt)
endforeach()

if(NOT PPO_BUILD_TESTS)
  return()
endif()
enable_testing()
find_package(GTest REQUIRED)
# The GoogleTest files, each named after the sections of ppo.hpp it proves. README.md's table says
# which; a file without a row there fails TutorialFiles.ReadmeTestCommandsRunTheTestsTheyName.
file(GLOB PPO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*_test.cpp)
add_executable(ppo_tests ${PPO_TEST_SOURCES})
target_include_directories(ppo_tests PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(ppo_tests PRIVATE ppo_tools GTest::gtest_main)
# The tests build at -O1, which compiles them much faster than -O3, and what they train is small.
# (The programs and the prebuilt trainers they run stay at the build type's -O3.)
target_compile_options(ppo_tests PRIVATE -O1)
# g++ 12 at -O1 (the sanitizer build) warns, wrongly, inside libstdc++'s <regex>, which the
# tutorial checker and check-numbers use: -Wmaybe-uninitialized on std::function in the regex's
# automaton (GCC bug 105562). The warning is in the library's header, not in the tests' code.
set_source_files_properties(${CMAKE_SOURCE_DIR}/tests/tutorial_test.cpp ${CMAKE_SOURCE_DIR}/tests/check_numbers.cpp
                            PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
target_compile_definitions(ppo_tests PRIVATE
  PPO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PPO_VECTORS_DIR="${CMAKE_SOURCE_DIR}/tests/vectors"
  PPO_CARTPOLE_BIN="$<TARGET_FILE:ppo_cartpole>")
target_compile_definitions(ppo_tests PRIVATE PPO_PENDULUM_BIN="$<TARGET_FILE:ppo_pendulum>"
  PPO_ACROBOT_BIN="$<TARGET_FILE:ppo_acrobot>")
add_dependencies(ppo_tests ppo_cartpole ppo_pendulum ppo_acrobot)

# The gradient checks a learner runs (make gradcheck): every op, a layer, the networks, the
# policies and the PPO loss against central differences; it exits 1 if any fails.
add_executable(gradcheck examples/gradcheck.cpp)
target_include_directories(gradcheck PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME GradCheck.EveryOpLayerNetworkPolicyAndTheLoss COMMAND gradcheck)
add_test(NAME GradCheck.AnArgumentIsRefused COMMAND sh -c "\"$1\" --quick 2> /dev/null; [ $? = 2 ]" sh $<TARGET_FILE:gradcheck>)

# The seed bands of `make figures` (examples/seed_band): what it prints is what it computes.
add_executable(seed_band examples/seed_band.cpp)
target_include_directories(seed_band PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME SeedBand.MedianAndQuartilesOfEachGroup COMMAND sh ${CMAKE_SOURCE_DIR}/tests/seed_band_test.sh $<TARGET_FILE:seed_band>)
# An output that another user owns in a sticky folder, or one marked immutable: refused before
# training; a trained agent whose rename fails is kept (as nobody, run by root; skipped otherwise).
add_test(NAME Outputs.StickyFolderRefusedBeforeTrainingAndTheAgentKept COMMAND sh ${CMAKE_SOURCE_DIR}/tests/sticky_folder_test.sh $<TARGET_FILE:ppo_cartpole>)
# A save killed before its rename leaves its temporary: the next save of the same path removes
# it, and nothing that is not provably one (as nobody, run by root; skipped otherwise).
add_test(NAME Outputs.ALeftoverTemporaryIsRemovedByTheNextSaveAndNothingElse COMMAND sh ${CMAKE_SOURCE_DIR}/tests/stale_temporary_test.sh $<TARGET_FILE:ppo_cartpole>)

# Two names of one new file through a bind mount (in a mount namespace of its own; skipped without one).
add_test(NAME Outputs.TwoNamesOfOneNewFileThroughABindMountAreRefused COMMAND sh ${CMAKE_SOURCE_DIR}/tests/bind_mount_alias_test.sh $<TARGET_FILE:ppo_cartpole>)
set_tests_properties(Outputs.TwoNamesOfOneNewFileThroughABindMountAreRefused PROPERTIES SKIP_RETURN_CODE 77)

# A constant that does not exist (a misspelling, CleanRL's name) stops make, naming the nearest one.
add_test(NAME ConfigNames.AConstantThatDoesNotExistIsRefused COMMAND sh ${CMAKE_SOURCE_DIR}/tests/config_names_test.sh ${CMAKE_SOURCE_DIR})

# make bench's ceiling (tests/bench_peak.cpp): its line, and each timing's GFLOP/s printed as a
# percentage of it by tests/bench.sh and tests/bench_tanh_relu.sh. Built here at CMake's flags, under
# another name than the Makefile's build/bench_peak (the programs' flags), which make bench runs.
add_executable(bench_peak_cmake tests/bench_peak.cpp)
add_test(NAME BenchPeak.ThePeakAndEachRowsPercentageOfIt COMMAND sh ${CMAKE_SOURCE_DIR}/tests/bench_peak_test.sh $<TARGET_FILE:bench_peak_cmake> ${CMAKE_SOURCE_DIR})

# --config: every constant once, its value, default or changed (a copy rebuilt by experiment.sh).
add_test(NAME ConfigFlag.EveryConstantItsValueAndWhetherItChanged COMMAND sh ${CMAKE_SOURCE_DIR}/tests/config_flag_test.sh ${CMAKE_SOURCE_DIR}
         $<TARGET_FILE:ppo_cartpole> $<TARGET_FILE:ppo_pendulum>)

# tutorial/experiment.sh takes names and values literally, or refuses them (nothing is run).
add_test(NAME Experiment.ValuesAreTakenLiterallyOrRefused COMMAND sh ${CMAKE_SOURCE_DIR}/tests/experiment_values_test.sh ${CMAKE_SOURCE_DIR})

# make check-numbers' checker (std only), and the test that it fails on what it exists to catch.
add_executable(check_numbers tests/check_numbers.cpp)
find_package(Threads REQUIRED)
target_link_libraries(check_numbers PRIVATE Threads::Threads)
add_test(NAME CheckNumbers.TheCheckerBites COMMAND sh ${CMAKE_SOURCE_DIR}/tests/check_numbers_test.sh $<TARGET_FILE:check_numbers>)

# The "Use" block at the top of ppo.hpp is a whole program: cut out, built as it says, run briefly.
add_test(NAME UseBlock.ACompleteProgram COMMAND bash ${CMAKE_SOURCE_DIR}/tests/use_block_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CXX_COMPILER})

# A configuration that cannot work must fail to compile, with a message that says why.
set(PPO_BAD_CONFIGS
  "1|the minibatches must divide the batch \\(num_envs \\* num_steps\\)|num_minibatches=3"
  "2|the clip range must lie in \\(0, 1\\)|clip_range=1.5"
  "3|the networks' input size must be the environment's observation size"
  "4|num_minibatches must be at least 1|num_minibatches=0"
  "5|eval_every_updates must be at least 1 \\(an evaluation every that many updates\\)|eval_every_updates=0"
  "6|periodic_eval_episodes must be at least 1|periodic_eval_episodes=0"
  "7|obs_clip and reward_clip must be positive|obs_clip=-1"
  "8|total_steps must lie in \\[1, 2\\^40\\]|total_steps=4611686018427387904"
  "9|does not fit in memory"
  "10|the environment needs `static constexpr const char\\* name`"
  "11|the environment needs `static constexpr int obs_dim`"
  "12|the policy's actions \\(Categorical<K>, Gaussian<D>\\) must be the environment's num_actions"
  "13|the environment needs `static constexpr int max_episode_steps`"
  "14|the environment needs `static constexpr double solved_return`"
  "15|std::uint64_t seed\\)` and `reset\\(\\)`"
  "16|the environment needs `ppo::StepResult<obs_dim> step"
  "17|the environment needs `std::string render\\(\\) const`"
  "18|a Gaussian policy needs an environment with `static constexpr double action_low, action_high`"
  "19|the environment's action_low must be below its action_high"
  "20|a configuration names Policy, Actor and Critic, not a Model"
  "21|a categorical policy has no initial_log_std or scale_actions \\(a Gaussian policy's: ppo::ContinuousDefaults\\)|initial_log_std=0.5"
  "22|a Gaussian policy needs initial_log_std and scale_actions"
  "23|a configuration needs `using Policy`")
foreach(bad IN LISTS PPO_BAD_CONFIGS)
  string(REPLACE "|" ";" parts "${bad}")
  list(GET parts 0 number)
  list(GET parts 1 message)
  add_test(NAME StaticAssert.BadConfig${number}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -DBAD_CASE=${number}
            -I${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/bad_config.cpp)
  set_tests_properties(StaticAssert.BadConfig${number} PROPERTIES PASS_REGULAR_EXPRESSION "${message}")
  # A value that makes the case (its third part) given with --set instead is refused at run time,
  # exit 2, in the same words (ppo::hyperparameter_problem).
  list(LENGTH parts length)
  if(length GREATER 2)
    list(GET parts 2 setting)
    add_test(NAME SetRefused.BadConfig${number}
      COMMAND sh -c "\"$0\" --set \"$1\" --quiet 2>&1; echo \"exit $?\"" $<TARGET_FILE:ppo_cartpole> ${setting})
    set_tests_properties(SetRefused.BadConfig${number} PROPERTIES PASS_REGULAR_EXPRESSION "--set ${setting}: ${message}\nexit 2\n$")
  endif()
endforeach()

option(PPO_SAME_NUMBERS_TEST "build the programs several ways and compare their results (Presets, and SameNumbers with PPO_MAINTAINER_TESTS)" ON)
# A preset is the recipe it names, whatever the programs' configurations say (tests/presets_test.sh:
# both programs changed as tutorial/experiment.sh changes them; every preset's result line and
# checkpoint must stay the same). It builds with make, as experiment.sh does; about 25 s.
if(PPO_SAME_NUMBERS_TEST)
  add_test(NAME Presets.TheSameWhateverTheProgramsSay COMMAND bash ${CMAKE_SOURCE_DIR}/tests/presets_test.sh ${CMAKE_SOURCE_DIR})
  set_tests_properties(Presets.TheSameWhateverTheProgramsSay PROPERTIES TIMEOUT 600)
endif()

# ---- the maintainers' tests (make test-all; make test leaves them out) -----------------------------
# They prove the project rather than teach it, and take minutes: the same numbers on every build,
# the fuzzers' corpora replayed, --set against rebuilt copies, the CMake package in outside projects. Labelled `maintainer`, so `ctest -L maintainer` runs them.
option(PPO_MAINTAINER_TESTS "also build and run the maintainers' tests (make test-all)" OFF)
if(PPO_MAINTAINER_TESTS)
  # The fuzz targets (the checkpoint loader, the command line, seed_band's curves, the markdown
  # reader), each built as a plain program that replays its corpus (make fuzz builds the same files
  # with libFuzzer).
  add_executable(fuzz_checkpoint tests/fuzz/fuzz_checkpoint.cpp)
  target_include_directories(fuzz_checkpoint PRIVATE ${CMAKE_SOURCE_DIR})
  add_test(NAME Fuzz.CheckpointCorpusReplays COMMAND fuzz_checkpoint ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/checkpoint)
  add_executable(fuzz_command_line tests/fuzz/fuzz_command_line.cpp)
  target_include_directories(fuzz_command_line PRIVATE ${CMAKE_SOURCE_DIR})
  add_test(NAME Fuzz.CommandLineCorpusReplays COMMAND fuzz_command_line ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/command_line)
  add_executable(fuzz_curve_csv tests/fuzz/fuzz_curve_csv.cpp)
  target_include_directories(fuzz_curve_csv PRIVATE ${CMAKE_SOURCE_DIR})
  add_test(NAME Fuzz.CurveCsvCorpusReplays COMMAND fuzz_curve_csv ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/curve_csv)
  add_executable(fuzz_markdown tests/fuzz/fuzz_markdown.cpp)
  target_include_directories(fuzz_markdown PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(fuzz_markdown PRIVATE Threads::Threads)
  add_test(NAME Fuzz.MarkdownCorpusReplays COMMAND fuzz_markdown ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/markdown)

  # The same numbers on every build: the programs built by make with several flag sets and both
  # compilers (where present), and by this CMake build, must give identical results, curves and
  # saved agents (tests/same_numbers.sh; about 2 minutes on 2 cores, and 8 more with the ARM64
  # build under qemu). (The sanitizer build turns it off: it would only repeat it.)
  if(PPO_SAME_NUMBERS_TEST)
    add_test(NAME SameNumbers.EveryBuildAndCompiler
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/same_numbers.sh ${CMAKE_SOURCE_DIR}
              $<TARGET_FILE:ppo_cartpole> $<TARGET_FILE:ppo_pendulum>)
    set_tests_properties(SameNumbers.EveryBuildAndCompiler PROPERTIES TIMEOUT 600)
  endif()
  # ppo.hpp as a CMake package: ppo::ppo by add_subdirectory, find_package after install, FetchContent
  # (three outside projects configured and built).
  add_test(NAME CMakePackage.ThreeWaysToLinkPpo COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cmake_package_test.sh ${CMAKE_SOURCE_DIR})
  # --set NAME=VALUE is bit for bit the program rebuilt with the constant (experiment.sh's copies of
  # three programs and a preset, each built with make). What --set refuses is in make test (Cli.*, SetRefused.*).
  add_test(NAME SetFlag.TheRunOfTheRebuiltProgram COMMAND bash ${CMAKE_SOURCE_DIR}/tests/set_flag_test.sh ${CMAKE_SOURCE_DIR})
  set_tests_properties(SetFlag.TheRunOfTheRebuiltProgram PROPERTIES RESOURCE_LOCK make_in_the_source_tree)
  # make run builds what it runs (a copy of the project: the defaults' trainer, not the preset's).
  add_test(NAME MakeRun.BuildsWhatItRuns COMMAND bash ${CMAKE_SOURCE_DIR}/tests/make_run_test.sh ${CMAKE_SOURCE_DIR})
  # A change made to one of the update's two losses and not the other stops training (about 20 s: two builds).
  add_test(NAME TwoLosses.AChangeToOneAloneStopsTraining COMMAND bash ${CMAKE_SOURCE_DIR}/tests/two_losses_test.sh ${CMAKE_SOURCE_DIR})
  set_tests_properties(Fuzz.CheckpointCorpusReplays Fuzz.CommandLineCorpusReplays Fuzz.CurveCsvCorpusReplays
                       Fuzz.MarkdownCorpusReplays CMakePackage.ThreeWaysToLinkPpo SetFlag.TheRunOfTheRebuiltProgram
                       MakeRun.BuildsWhatItRuns TwoLosses.AChangeToOneAloneStopsTraining PROPERTIES LABELS maintainer)
  if(PPO_SAME_NUMBERS_TEST)
    set_tests_properties(SameNumbers.EveryBuildAndCompiler PROPERTIES LABELS maintainer)
  endif()
endif()

# Four tests build with make in the source tree (tutorial/experiment.sh, the Makefile's prebuilt
# objects): never two at once, which would write the same objects side by side.
set_tests_properties(Experiment.ValuesAreTakenLiterallyOrRefused ConfigFlag.EveryConstantItsValueAndWhetherItChanged
                     PROPERTIES RESOURCE_LOCK make_in_the_source_tree)
if(PPO_SAME_NUMBERS_TEST)
  set_tests_properties(Presets.TheSameWhateverTheProgramsSay PROPERTIES RESOURCE_LOCK make_in_the_source_tree COST 1000)
endif()
# The longest tests first (CTest starts tests in descending COST when it has no timings of its own,
# as on a fresh clone): those that build with make, one after another, and the Use block's build,
# while the other job runs the short tests beside them. (Presets, the longest, used to start last
# and run alone.)
set_tests_properties(ConfigFlag.EveryConstantItsValueAndWhetherItChanged PROPERTIES COST 900)
set_tests_properties(Experiment.ValuesAreTakenLiterallyOrRefused PROPERTIES COST 800)
set_tests_properties(UseBlock.ACompleteProgram PROPERTIES COST 700)

include(GoogleTest)
# The test binary decides at start-up which vector files are test cases (tests/vectors/, and the
# folder PPO_EXTRA_VECTORS names), so the list of tests must be read afresh at every ctest run.
# PRE_TEST discovery reads it when ctest runs, but caches it until the binary changes: this
# script, run by ctest before the discovery's own, forgets that cache.
set(PPO_FORGET_TEST_LIST "${CMAKE_CURRENT_BINARY_DIR}/forget_test_list.cmake")
file(WRITE "${PPO_FORGET_TEST_LIST}"
  "file(GLOB cached \"${CMAKE_CURRENT_BINARY_DIR}/ppo_tests*_tests.cmake\")\n"
  "if(cached)\n  file(REMOVE \${cached})\nendif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${PPO_FORGET_TEST_LIST}")
gtest_discover_tests(ppo_tests DISCOVERY_MODE PRE_TEST)
