# Our YADE plugin library, compiled against a YADE built by engines/yade.sh (never part of
# YADE's own build, so editing a plugin recompiles only this library).
# The ABI-relevant flags (Real type, OpenMP, logger, Eigen options, include paths) are
# the ones YADE used for its own pkg/dem plugins, recorded at YADE build time.
file(STRINGS "${YADE_PREFIX}/yade-plugin-flags.txt" YADE_PLUGIN_FLAGS)
file(GLOB_RECURSE _yade_core_lib "${YADE_PREFIX}/lib*/libyade.so")
if(NOT _yade_core_lib)
  message(FATAL_ERROR "libyade.so not found under ${YADE_PREFIX}; rebuild YADE with engines/yade.sh")
endif()
list(GET _yade_core_lib 0 YADE_CORE_LIB)
get_filename_component(YADE_LIB_DIR "${YADE_CORE_LIB}" DIRECTORY)
get_filename_component(YADE_LIB_DIR_NAME "${YADE_LIB_DIR}" NAME)           # yade-2026.1.0
file(RELATIVE_PATH YADE_LIB_REL "${YADE_PREFIX}" "${YADE_LIB_DIR}")      # lib/.../yade-2026.1.0

add_library(crystal_dem_yade SHARED BondFormation.cpp BondLaw.cpp Engines.cpp Creep.cpp
  ColliderTrigger.cpp # ColliderTrigger: the collider in a deforming periodic cell (tensile test)
  BondArray.cpp)      # the lean bond path (issue 11 item 2), see CRYSTAL_DEM_LEAN below

# --- lean bond path (issue 11 item 2) ---
# AnisoBondArray needs the collider's per-pair veto, a YADE patch
# (engines/patches/yade/01-collider-pair-veto.patch). Against a YADE without it the plugin is
# built without that engine (BondArray.cpp then only says "no bonds held outside the
# container"), so the unpatched YADE keeps working; ys.engines(lean=True) then fails with
# "no AnisoBondArray". The patched YADE is detected from its source header.
file(STRINGS "${YADE_PREFIX}/yade-plugin-src.txt" _yade_src_dirs)
list(GET _yade_src_dirs 0 _yade_src)
set(CRYSTAL_DEM_LEAN OFF)
if(EXISTS "${_yade_src}/pkg/common/Collider.hpp")
  file(STRINGS "${_yade_src}/pkg/common/Collider.hpp" _veto REGEX "class PairVeto")
  if(_veto)
    set(CRYSTAL_DEM_LEAN ON)
  endif()
endif()
message(STATUS "crystal-dem: lean bond path (AnisoBondArray, YADE with the pair-veto patch): ${CRYSTAL_DEM_LEAN}")
if(CRYSTAL_DEM_LEAN)
  target_compile_definitions(crystal_dem_yade PRIVATE CRYSTAL_DEM_LEAN=1)
endif()
# --- end lean bond path ---
target_compile_options(crystal_dem_yade PRIVATE ${YADE_PLUGIN_FLAGS})
target_link_libraries(crystal_dem_yade PRIVATE crystal_bond
  "${YADE_LIB_DIR}/libpkg_dem.so" "${YADE_LIB_DIR}/libpkg_common.so" "${YADE_CORE_LIB}")
set_target_properties(crystal_dem_yade PROPERTIES BUILD_RPATH "${YADE_LIB_DIR}")

# An overlay prefix: YADE's install mirrored as symlinks plus our library, so that YADE's
# plugin scan (every lib*.so under its lib dir) finds ours without touching the cache.
set(OVERLAY "${CMAKE_BINARY_DIR}/yade-overlay")
add_custom_command(TARGET crystal_dem_yade POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DSRC=${YADE_PREFIX} -DDST=${OVERLAY} -P ${CMAKE_CURRENT_SOURCE_DIR}/mirror.cmake
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:crystal_dem_yade> "${OVERLAY}/${YADE_LIB_REL}/libcrystal_dem_yade.so"
  VERBATIM)
file(GLOB _launcher "${YADE_PREFIX}/bin/yade-*")
list(GET _launcher 0 YADE_LAUNCHER)
get_filename_component(YADE_LAUNCHER_NAME "${YADE_LAUNCHER}" NAME)
file(WRITE "${CMAKE_BINARY_DIR}/yade-launcher.txt" "${OVERLAY}/bin/${YADE_LAUNCHER_NAME}\n")

# YADE's headers (boost.python, serialization, Eigen) dominate compile time: precompile them
# once, so that editing one plugin file recompiles only that file's own code.
target_precompile_headers(crystal_dem_yade PRIVATE
  <core/Scene.hpp> <core/GlobalEngine.hpp> <core/Dispatching.hpp> <core/Material.hpp>
  <pkg/common/NormShearPhys.hpp> <pkg/common/Sphere.hpp> <pkg/dem/ScGeom.hpp>)
