# Sanitizer build for `make fuzz` (scripts/fuzz.sh configures it under build/fuzz with clang): the pure C++ core
# (src/core/**/*.cpp, the simulator and case-study maps included) plus ros_glue::makeView (src/ros/point_cloud.cpp,
# header-only ROS message types, no ROS libraries) instrumented with ASan + UBSan + libFuzzer coverage; one libFuzzer
# binary per target; the seed writer; and the core's unit tests (test/unit/*_test.cpp without the _ros_ ones) under ASan + UBSan.
# Separate from the catkin build: nothing here runs in `make test`.
cmake_minimum_required(VERSION 3.16)
project(interaction_lane_grid_fuzz CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz build needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
get_filename_component(ILG_REPO ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
get_filename_component(ILG_SHARED_DATA_DIR ${ILG_REPO}/../shared/data ABSOLUTE)

find_package(Eigen3 REQUIRED)
find_package(GEOS REQUIRED)
find_package(pugixml REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(GTest REQUIRED)
find_path(GeographicLib_INCLUDE_DIR GeographicLib/LocalCartesian.hpp REQUIRED)
find_library(GeographicLib_LIBRARY NAMES GeographicLib REQUIRED)

# -O1 -g: fast enough to fuzz, stacks still readable. UBSan findings abort (a finding, not a log line); float
# division by zero is left out: the core divides by zero on purpose and checks for the infinities it gets.
set(ILG_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(-O1 -g ${ILG_SANITIZE} -Wall -Wextra)
add_link_options(${ILG_SANITIZE})

file(GLOB_RECURSE ILG_CORE_SOURCES CONFIGURE_DEPENDS ${ILG_REPO}/src/core/*.cpp)
add_library(ilg_core_sanitized STATIC ${ILG_CORE_SOURCES} ${ILG_REPO}/src/ros/point_cloud.cpp)
# Coverage instrumentation for the fuzzers (harmless in the unit tests: without libFuzzer the hooks are no-ops).
target_compile_options(ilg_core_sanitized PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(ilg_core_sanitized PUBLIC ${ILG_REPO}/include)
target_include_directories(ilg_core_sanitized SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR} ${GeographicLib_INCLUDE_DIR})
target_include_directories(ilg_core_sanitized SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ilg_core_sanitized PUBLIC GEOS::geos_c pugixml::pugixml yaml-cpp ${GeographicLib_LIBRARY}
                      opencv_core opencv_imgproc)

set(ILG_FUZZ_TARGETS osm_loader point_cloud scenario characterizer local_map)
foreach(target ${ILG_FUZZ_TARGETS})
  add_executable(fuzz_${target} ${target}_fuzz.cpp)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} ilg_core_sanitized)
endforeach()

# The targets' bodies without their entry points: the seed writer needs their encoders.
list(TRANSFORM ILG_FUZZ_TARGETS APPEND _fuzz.cpp OUTPUT_VARIABLE ILG_FUZZ_SOURCES)
add_executable(fuzz_write_seeds write_seeds.cpp ${ILG_FUZZ_SOURCES})
target_compile_definitions(fuzz_write_seeds PRIVATE ILG_FUZZ_REPLAY)
target_link_libraries(fuzz_write_seeds ilg_core_sanitized)

# The simulation-only truth, for its own test (as in the catkin build: its own library).
file(GLOB ILG_TRUTH_SOURCES CONFIGURE_DEPENDS ${ILG_REPO}/src/truth/*.cpp)
add_library(ilg_truth_sanitized STATIC ${ILG_TRUTH_SOURCES})
target_link_libraries(ilg_truth_sanitized PUBLIC ilg_core_sanitized GEOS::geos_c)

# The core's unit tests under ASan + UBSan (the ROS ones need the catkin build).
file(GLOB ILG_UNIT_TESTS CONFIGURE_DEPENDS ${ILG_REPO}/test/unit/*_test.cpp)
list(FILTER ILG_UNIT_TESTS EXCLUDE REGEX "_ros_test\\.cpp$")
# ... and the tests that drive the catkin build's tools (lane_map_tool, generate_maps): not built here.
list(FILTER ILG_UNIT_TESTS EXCLUDE REGEX "/(lane_map_tool|lanelet2_agreement)_test\\.cpp$")
foreach(test_src ${ILG_UNIT_TESTS})
  get_filename_component(test_name ${test_src} NAME_WE)
  add_executable(asan_${test_name} ${test_src})
  # Every test may use the truth (vru_simulator_test does as well as lane_grid_truth_test): a static library links
  # only what a test uses.
  target_link_libraries(asan_${test_name} ilg_truth_sanitized ilg_core_sanitized GTest::gtest_main)
  target_include_directories(asan_${test_name} PRIVATE ${ILG_REPO}/test)
  target_compile_definitions(asan_${test_name} PRIVATE ILG_SHARED_DATA_DIR="${ILG_SHARED_DATA_DIR}"
                             ILG_SOURCE_DIR="${ILG_REPO}" ILG_TOOL_DIR="${CMAKE_CURRENT_BINARY_DIR}")
endforeach()
