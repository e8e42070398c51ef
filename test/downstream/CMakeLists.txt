# Built by test/unit/downstream_package_ros_test.cpp against the devel space, as a planner team would use the
# package: only what catkin exports (no knowledge of GEOS, pugixml, yaml-cpp or GeographicLib here).
cmake_minimum_required(VERSION 3.16)
project(ilg_downstream_check)
set(CMAKE_CXX_STANDARD 17)
find_package(catkin REQUIRED COMPONENTS interaction_lane_grid)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS})
# every_header.cpp is written by the test: one #include per public header of the package.
add_executable(core_user core_user.cpp every_header.cpp)
target_link_libraries(core_user ${catkin_LIBRARIES})
