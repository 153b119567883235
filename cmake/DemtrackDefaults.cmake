# Project-wide compile settings applied per target, so third-party code
# found through find_package is never built with our warning flags.

set(DEMTRACK_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

if(DEMTRACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(DEMTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DEMTRACK_FUZZ needs clang (use the 'fuzz' preset)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# demtrack_defaults(<target>): warnings (errors with DEMTRACK_WERROR) and
# the project root as include root, so headers are included as
# "fusion/dem.hpp", "drivers/packet.hpp", ... everywhere.
function(demtrack_defaults target)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR})
    return()
  endif()
  target_compile_options(${target} PRIVATE ${DEMTRACK_WARNINGS})
  if(DEMTRACK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

# demtrack_library(<name> <folder>): a static library of every .cpp in
# <folder> and its rooms (subfolders) except program entry points
# (*_main.cpp), with our defaults. Header-only (INTERFACE) until the folder
# has sources. Globbing lets each room grow without edits to a shared list;
# the rooms' boundaries are kept by tests/layering/check-layering.
function(demtrack_library name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS "${folder}/*.cpp")
  list(FILTER sources EXCLUDE REGEX "_main\\.cpp$")
  if(sources)
    add_library(${name} STATIC ${sources})
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    demtrack_defaults(${name})
  else()
    add_library(${name} INTERFACE)
    demtrack_defaults(${name})
  endif()
endfunction()

# demtrack_link(<name> <deps...>): link PUBLIC for a static library,
# INTERFACE for a header-only one.
function(demtrack_link name)
  get_target_property(type ${name} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_link_libraries(${name} INTERFACE ${ARGN})
  else()
    target_link_libraries(${name} PUBLIC ${ARGN})
  endif()
endfunction()
