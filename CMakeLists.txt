# The same targets as the Makefile, for CMake users; the tests run under CTest.
#   cmake -S . -B build && cmake --build build && (cd build && ctest --output-on-failure)
cmake_minimum_required(VERSION 3.18)
project(ppo_cpp CXX)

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

add_executable(ppo_cartpole ppo_cartpole.cpp)
if(EXISTS ${CMAKE_SOURCE_DIR}/ppo_pendulum.cpp)
  add_executable(ppo_pendulum ppo_pendulum.cpp)
endif()

enable_testing()
find_package(GTest REQUIRED)
file(GLOB PPO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*_test.cpp)
add_executable(ppo_tests ${PPO_TEST_SOURCES})
target_include_directories(ppo_tests PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(ppo_tests PRIVATE GTest::gtest_main)
target_compile_definitions(ppo_tests PRIVATE
  PPO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PPO_VECTORS_DIR="${CMAKE_SOURCE_DIR}/tests/vectors"
  PPO_CARTPOLE_BIN="$<TARGET_FILE:ppo_cartpole>")
if(TARGET ppo_pendulum)
  target_compile_definitions(ppo_tests PRIVATE PPO_PENDULUM_BIN="$<TARGET_FILE:ppo_pendulum>")
  add_dependencies(ppo_tests ppo_pendulum)
endif()
add_dependencies(ppo_tests ppo_cartpole)

include(GoogleTest)
# PRE_TEST: the test list is read when ctest runs, so PPO_EXTRA_VECTORS set at that moment
# adds its files' test cases.
gtest_discover_tests(ppo_tests DISCOVERY_MODE PRE_TEST)
