cmake_minimum_required(VERSION 3.16)
project(interaction_lane_grid)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra -Wpedantic)

set(ILG_ROS_DEPS
  roscpp nodelet pluginlib std_msgs geometry_msgs nav_msgs sensor_msgs visualization_msgs diagnostic_msgs
  diagnostic_updater tf2 tf2_ros tf2_geometry_msgs tf2_eigen tf2_msgs rosbag dynamic_reconfigure)

find_package(catkin REQUIRED COMPONENTS ${ILG_ROS_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(GEOS REQUIRED)
find_package(pugixml REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # lane_map_tool's JSON output (header only)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_path(GeographicLib_INCLUDE_DIR GeographicLib/LocalCartesian.hpp REQUIRED)
find_library(GeographicLib_LIBRARY NAMES GeographicLib REQUIRED)

# ---------------------------------------------------------------- messages
# Every .msg in msg/ is generated; after changing a message's dependencies re-run cmake.
add_message_files(DIRECTORY msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs sensor_msgs)

# catkin_package() cannot export imported targets (its generated config would pass GEOS::geos_c as a -l flag): the
# core's third-party libraries and headers go out as paths, so that a package linking the core builds
# (test/unit/downstream_package_ros_test.cpp builds test/downstream/ against the devel space).
# An imported target's library file and headers, following interface targets (pugixml::pugixml -> pugixml::shared).
function(ilg_resolve_imported target libs_var incs_var)
  get_target_property(type ${target} TYPE)
  get_target_property(incs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(incs)
    list(APPEND ${incs_var} ${incs})
  endif()
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(location ${target} LOCATION)
    if(NOT location)
      message(FATAL_ERROR "no library file for the imported target ${target}: cannot export it")
    endif()
    list(APPEND ${libs_var} ${location})
  endif()
  get_target_property(links ${target} INTERFACE_LINK_LIBRARIES)
  foreach(link ${links})
    if(TARGET ${link})
      ilg_resolve_imported(${link} ${libs_var} ${incs_var})
    endif()
  endforeach()
  set(${libs_var} ${${libs_var}} PARENT_SCOPE)
  set(${incs_var} ${${incs_var}} PARENT_SCOPE)
endfunction()
set(ILG_CORE_DEPS_INCLUDE_DIRS ${EIGEN3_INCLUDE_DIR} ${GeographicLib_INCLUDE_DIR})
set(ILG_CORE_DEPS_LIBRARIES ${GeographicLib_LIBRARY})
foreach(dep GEOS::geos_c pugixml::pugixml)
  ilg_resolve_imported(${dep} ILG_CORE_DEPS_LIBRARIES ILG_CORE_DEPS_INCLUDE_DIRS)
endforeach()
list(REMOVE_DUPLICATES ILG_CORE_DEPS_INCLUDE_DIRS)
list(REMOVE_DUPLICATES ILG_CORE_DEPS_LIBRARIES)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES interaction_lane_grid_core interaction_lane_grid_case_study interaction_lane_grid_ros
  CATKIN_DEPENDS ${ILG_ROS_DEPS} message_runtime
  DEPENDS ILG_CORE_DEPS)

# ---------------------------------------------------------------- core (no ROS)
# What runs on the car, in layer folders (docs/architecture.md): common/ map/ aoi/ perception/ grid/ pipeline/.
file(GLOB ILG_CORE_SOURCES CONFIGURE_DEPENDS src/core/common/*.cpp src/core/map/*.cpp src/core/aoi/*.cpp
     src/core/perception/*.cpp src/core/grid/*.cpp src/core/pipeline/*.cpp)
add_library(interaction_lane_grid_core ${ILG_CORE_SOURCES})
# No ROS by construction: not even the generated messages' folder that gencpp adds to the whole directory
# (directory-wide include_directories() are avoided below for the same reason: they reach existing targets too).
set_property(TARGET interaction_lane_grid_core PROPERTY INCLUDE_DIRECTORIES "")
target_include_directories(interaction_lane_grid_core PUBLIC include)
target_include_directories(interaction_lane_grid_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR} ${GeographicLib_INCLUDE_DIR})
target_include_directories(interaction_lane_grid_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(interaction_lane_grid_core PUBLIC GEOS::geos_c pugixml::pugixml ${GeographicLib_LIBRARY}
                      PRIVATE opencv_core opencv_imgproc)

# The generated maps of the paper's case studies and `builtin:NAME` map sources (src/core/case_study/): map data,
# no sensor model and no YAML; the lane-map server serves them for the demo and the tests, a planner need not link it.
file(GLOB ILG_CASE_STUDY_SOURCES CONFIGURE_DEPENDS src/core/case_study/*.cpp)
add_library(interaction_lane_grid_case_study ${ILG_CASE_STUDY_SOURCES})
set_property(TARGET interaction_lane_grid_case_study PROPERTY INCLUDE_DIRECTORIES "")
target_link_libraries(interaction_lane_grid_case_study PUBLIC interaction_lane_grid_core pugixml::pugixml
                      ${GeographicLib_LIBRARY})

# ---------------------------------------------------------------- simulator (no ROS; the car's nodelets do not link it)
# LiDAR world and ray caster, scenario files (YAML), the simulator (src/core/sim/).
file(GLOB ILG_SIM_SOURCES CONFIGURE_DEPENDS src/core/sim/*.cpp)
add_library(interaction_lane_grid_sim ${ILG_SIM_SOURCES})
set_property(TARGET interaction_lane_grid_sim PROPERTY INCLUDE_DIRECTORIES "")
target_link_libraries(interaction_lane_grid_sim PUBLIC interaction_lane_grid_core interaction_lane_grid_case_study
                      yaml-cpp)

# ---------------------------------------------------------------- simulation-only ground truth (no ROS)
# The lane-grid truth of simulated scans (docs/ground_truth.md): its own library, so that neither the core nor the
# nodelets can use it, and it shares no code with the characterizer it checks.
file(GLOB ILG_TRUTH_SOURCES CONFIGURE_DEPENDS src/truth/*.cpp)
add_library(interaction_lane_grid_truth ${ILG_TRUTH_SOURCES})
set_property(TARGET interaction_lane_grid_truth PROPERTY INCLUDE_DIRECTORIES "")
target_link_libraries(interaction_lane_grid_truth PUBLIC interaction_lane_grid_sim GEOS::geos_c)

# ---------------------------------------------------------------- ROS glue
file(GLOB ILG_ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
add_library(interaction_lane_grid_ros ${ILG_ROS_SOURCES})
# Everything that links the ROS glue (nodelets, tools, RViz plugin, ROS tests) gets ROS's headers from it.
target_include_directories(interaction_lane_grid_ros PUBLIC include)
target_include_directories(interaction_lane_grid_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(interaction_lane_grid_ros interaction_lane_grid_core ${catkin_LIBRARIES})
add_dependencies(interaction_lane_grid_ros ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------- evaluation (tools and tests only)
# A LaneGrid against the truth by class: lane_grid_report and the e2e/offline tests link it; the nodelets do not.
file(GLOB ILG_EVAL_SOURCES CONFIGURE_DEPENDS src/eval/*.cpp)
add_library(interaction_lane_grid_eval ${ILG_EVAL_SOURCES})
target_include_directories(interaction_lane_grid_eval PUBLIC include)
target_include_directories(interaction_lane_grid_eval SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(interaction_lane_grid_eval ${catkin_LIBRARIES})
add_dependencies(interaction_lane_grid_eval ${PROJECT_NAME}_generate_messages_cpp)

# One thin nodelet per file, all in one plugin library (listed in nodelet_plugins.xml).
file(GLOB ILG_NODELET_SOURCES CONFIGURE_DEPENDS src/nodelets/*.cpp)
add_library(interaction_lane_grid_nodelets ${ILG_NODELET_SOURCES})
target_link_libraries(interaction_lane_grid_nodelets interaction_lane_grid_ros interaction_lane_grid_case_study
                      ${catkin_LIBRARIES})
add_dependencies(interaction_lane_grid_nodelets ${PROJECT_NAME}_generate_messages_cpp)

# Command-line tools: src/tools/NAME.cpp becomes the executable NAME.
file(GLOB ILG_TOOL_SOURCES CONFIGURE_DEPENDS src/tools/*.cpp)
foreach(tool_src ${ILG_TOOL_SOURCES})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_link_libraries(${tool} interaction_lane_grid_ros interaction_lane_grid_case_study ${catkin_LIBRARIES})
  add_dependencies(${tool} ${PROJECT_NAME}_generate_messages_cpp)
  if(tool STREQUAL "simulate_scenario")
    target_link_libraries(${tool} interaction_lane_grid_truth)
  endif()
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
target_link_libraries(lane_map_tool nlohmann_json::nlohmann_json)
target_link_libraries(lane_grid_report interaction_lane_grid_eval)
# Reads the nodelets' parameter files (YAML) without a ROS master.
target_link_libraries(offline_lane_grid yaml-cpp)

# RViz display plugin (listed in rviz_plugins.xml). Qt's moc runs for this target only.
find_package(rviz REQUIRED)
find_package(Qt5 REQUIRED COMPONENTS Widgets)
file(GLOB ILG_RVIZ_SOURCES CONFIGURE_DEPENDS src/rviz/*.cpp src/rviz/*.h)
add_library(interaction_lane_grid_rviz ${ILG_RVIZ_SOURCES})
set_target_properties(interaction_lane_grid_rviz PROPERTIES AUTOMOC ON)
target_include_directories(interaction_lane_grid_rviz SYSTEM PRIVATE ${rviz_INCLUDE_DIRS})
target_link_libraries(interaction_lane_grid_rviz interaction_lane_grid_ros ${rviz_LIBRARIES} Qt5::Widgets ${catkin_LIBRARIES})
# Ogre's and Qt's headers are not -Wpedantic clean.
target_compile_options(interaction_lane_grid_rviz PRIVATE -Wno-pedantic -Wno-unused-parameter)
add_dependencies(interaction_lane_grid_rviz ${PROJECT_NAME}_generate_messages_cpp)
# The four-panel view: one window, four librviz views (launch/four_panel.launch).
file(GLOB ILG_RVIZ_VIEW_SOURCES CONFIGURE_DEPENDS src/rviz/four_panel_view/*.cpp src/rviz/four_panel_view/*.h)
add_executable(four_panel_view ${ILG_RVIZ_VIEW_SOURCES})
set_target_properties(four_panel_view PROPERTIES AUTOMOC ON)
target_include_directories(four_panel_view SYSTEM PRIVATE ${rviz_INCLUDE_DIRS} ${catkin_INCLUDE_DIRS})
target_link_libraries(four_panel_view ${rviz_LIBRARIES} Qt5::Widgets X11 ${catkin_LIBRARIES})
target_compile_options(four_panel_view PRIVATE -Wno-pedantic -Wno-unused-parameter)
install(TARGETS four_panel_view RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS interaction_lane_grid_core interaction_lane_grid_case_study interaction_lane_grid_sim
        interaction_lane_grid_ros interaction_lane_grid_nodelets
        interaction_lane_grid_rviz interaction_lane_grid_truth interaction_lane_grid_eval
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config rviz scenarios DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml rviz_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------- tests
# The shared data folder sits beside the repository (resolve the workspace's links to it first).
get_filename_component(ILG_PACKAGE_XML_REAL ${CMAKE_CURRENT_SOURCE_DIR}/package.xml REALPATH)
get_filename_component(ILG_REPO_REAL ${ILG_PACKAGE_XML_REAL} DIRECTORY)
get_filename_component(ILG_SHARED_DATA_DIR ${ILG_REPO_REAL}/../shared/data ABSOLUTE)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB ILG_UNIT_TESTS CONFIGURE_DEPENDS test/unit/*_test.cpp)
  foreach(test_src ${ILG_UNIT_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    catkin_add_gtest(${test_name} ${test_src} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    target_link_libraries(${test_name} interaction_lane_grid_sim GTest::gtest_main)
    target_include_directories(${test_name} PRIVATE test)  # test/support/
    if(test_name STREQUAL "lane_grid_truth_test" OR test_name STREQUAL "vru_simulator_test")
      target_link_libraries(${test_name} interaction_lane_grid_truth)
    endif()
    if(test_name STREQUAL "offline_lane_grid_ros_test" OR test_name STREQUAL "deskew_scenario_ros_test" OR
       test_name STREQUAL "vru_e2e_ros_test" OR test_name STREQUAL "lane_grid_compare_ros_test")
      target_link_libraries(${test_name} interaction_lane_grid_eval)
    endif()
    # *_ros_test.cpp: unit tests of the ROS glue and tools (no roscore either), with the ROS libraries.
    if(test_name MATCHES "_ros_test$")
      target_link_libraries(${test_name} interaction_lane_grid_ros ${catkin_LIBRARIES})
      add_dependencies(${test_name} ${PROJECT_NAME}_generate_messages_cpp simulate_scenario offline_lane_grid)
    endif()
    if(test_name STREQUAL "plugins_ros_test")
      target_include_directories(${test_name} SYSTEM PRIVATE ${rviz_INCLUDE_DIRS})
      target_link_libraries(${test_name} ${rviz_LIBRARIES} Qt5::Widgets)
      add_dependencies(${test_name} interaction_lane_grid_nodelets interaction_lane_grid_rviz)
    endif()
    # The AOI display's path transitions (src/rviz/path_transitions.cpp: no Ogre, compiled in).
    if(test_name STREQUAL "path_transitions_ros_test")
      target_sources(${test_name} PRIVATE src/rviz/path_transitions.cpp)
      target_include_directories(${test_name} PRIVATE src/rviz)
    endif()
    # Runs scripts/snapshot.sh (the whole stack and the four-panel view) and reads the picture.
    if(test_name STREQUAL "snapshot_ros_test")
      target_include_directories(${test_name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
      target_link_libraries(${test_name} opencv_core opencv_imgcodecs)
      add_dependencies(${test_name} interaction_lane_grid_nodelets interaction_lane_grid_rviz four_panel_view lane_grid_report)
    endif()
    # Drives lane_map_tool and generate_maps against Lanelet2 (test/lanelet2/, scripts/lanelet2_venv.sh).
    if(test_name STREQUAL "lanelet2_agreement_test" OR test_name STREQUAL "lane_map_tool_test")
      add_dependencies(${test_name} lane_map_tool generate_maps)
    endif()
    # Replays the fuzz targets' seeds and found inputs through the targets' own code (README "Fuzzing").
    if(test_name STREQUAL "fuzz_regressions_ros_test")
      file(GLOB ILG_FUZZ_TARGET_SOURCES CONFIGURE_DEPENDS test/fuzz/*_fuzz.cpp)
      target_sources(${test_name} PRIVATE ${ILG_FUZZ_TARGET_SOURCES})
      target_compile_definitions(${test_name} PRIVATE ILG_FUZZ_REPLAY)
    endif()
    target_compile_definitions(${test_name} PRIVATE
      ILG_SHARED_DATA_DIR="${ILG_SHARED_DATA_DIR}" ILG_SOURCE_DIR="${ILG_REPO_REAL}"
      ILG_TOOL_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  endforeach()

  # test/rostest/NAME.test runs test/rostest/NAME.cpp (a gtest ROS node) when that file exists.
  file(GLOB ILG_ROSTESTS CONFIGURE_DEPENDS test/rostest/*.test)
  foreach(launch_file ${ILG_ROSTESTS})
    get_filename_component(rt_name ${launch_file} NAME_WE)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test/rostest/${rt_name}.cpp)
      add_rostest_gtest(rostest_${rt_name} ${launch_file} test/rostest/${rt_name}.cpp)
      target_link_libraries(rostest_${rt_name} interaction_lane_grid_ros ${catkin_LIBRARIES} ${GTEST_LIBRARIES})
      target_include_directories(rostest_${rt_name} PRIVATE test)  # test/support/
      if(rt_name STREQUAL "end_to_end")
        target_link_libraries(rostest_${rt_name} interaction_lane_grid_eval)
      endif()
      add_dependencies(rostest_${rt_name} ${PROJECT_NAME}_generate_messages_cpp interaction_lane_grid_nodelets)
      target_compile_definitions(rostest_${rt_name} PRIVATE
        ILG_TOOL_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}" ILG_SOURCE_DIR="${ILG_REPO_REAL}")
      if(TARGET simulate_scenario)
        add_dependencies(rostest_${rt_name} simulate_scenario)
      endif()
    else()
      add_rostest(${launch_file})
    endif()
  endforeach()
endif()

# ---------------------------------------------------------------- benchmarks (Google Benchmark, not tests)
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB ILG_BENCHES CONFIGURE_DEPENDS bench/*_bench.cpp)
  foreach(bench_src ${ILG_BENCHES})
    get_filename_component(bench_name ${bench_src} NAME_WE)
    add_executable(${bench_name} ${bench_src})
    target_link_libraries(${bench_name} interaction_lane_grid_sim benchmark::benchmark)
    # *_ros_bench.cpp: what the ROS glue costs (message conversions), with the ROS libraries.
    if(bench_name MATCHES "_ros_bench$")
      target_link_libraries(${bench_name} interaction_lane_grid_ros ${catkin_LIBRARIES})
      add_dependencies(${bench_name} ${PROJECT_NAME}_generate_messages_cpp)
    endif()
    target_include_directories(${bench_name} PRIVATE test)  # test/support/
    target_compile_definitions(${bench_name} PRIVATE
      ILG_SHARED_DATA_DIR="${ILG_SHARED_DATA_DIR}" ILG_SOURCE_DIR="${ILG_REPO_REAL}")
  endforeach()
endif()
