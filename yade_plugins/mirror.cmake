# Mirror SRC into DST as a tree of real directories and symlinked files (like cp -rs),
# only once per YADE prefix (a stamp records which prefix the overlay mirrors).
if(EXISTS "${DST}/.mirror-of")
  file(READ "${DST}/.mirror-of" _was)
  if(_was STREQUAL SRC)
    return()
  endif()
  file(REMOVE_RECURSE "${DST}")
endif()
execute_process(COMMAND cp -rs "${SRC}" "${DST}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "could not mirror ${SRC} into ${DST}")
endif()
file(WRITE "${DST}/.mirror-of" "${SRC}")
