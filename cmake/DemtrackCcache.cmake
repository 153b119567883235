# Compiler cache: every build of every checkout shares ~/.cache/ccache (or
# $CCACHE_DIR). Paths are hashed relative to the build folder
# (CCACHE_BASEDIR = the source root) and the working folder is left out
# (CCACHE_NOHASHDIR), so a fresh clone elsewhere - CI's - hits the objects
# an earlier build of the same sources left. Debug info then names the
# sources relative to the build folder, which gdb resolves from there.
option(DEMTRACK_CCACHE "Compile through ccache when it is installed" ON)
if(DEMTRACK_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(DEMTRACK_CCACHE_PROGRAM ccache)
  if(DEMTRACK_CCACHE_PROGRAM)
    set(launcher ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
        CCACHE_NOHASHDIR=true ${DEMTRACK_CCACHE_PROGRAM})
    set(CMAKE_C_COMPILER_LAUNCHER ${launcher})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${launcher})
    message(STATUS "demtrack: compiling through ${DEMTRACK_CCACHE_PROGRAM}")
  endif()
endif()
