# Root build: the engine-neutral bond core (header-only) and its unit tests, the YADE
# plugin library (when YADE_PREFIX points at a YADE built by engines/yade.sh) and, later,
# the LIGGGHTS build. Engines themselves are built and cached by engines/*.sh.
cmake_minimum_required(VERSION 3.16)
project(crystal_dem CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(crystal_bond INTERFACE)
target_include_directories(crystal_bond INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crystal_bond INTERFACE Eigen3::Eigen)

enable_testing()
add_subdirectory(tests/core)

set(YADE_PREFIX "" CACHE PATH "Install prefix of a YADE built by engines/yade.sh")
if(YADE_PREFIX)
  add_subdirectory(yade_plugins)
endif()
