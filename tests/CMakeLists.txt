# Test suites. Each area folder (tests/fusion, tests/drivers, ...) owns its
# CMakeLists.txt and registers its suites with the helpers below.
if(DEMTRACK_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

find_package(GTest REQUIRED)
include(GoogleTest)

# demtrack_test(<name> SOURCES <files...> LIBS <targets...> [LABELS <l...>])
# One GoogleTest executable; each TEST becomes its own ctest entry.
function(demtrack_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS;ENV" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  demtrack_defaults(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} demtrack_source_root GTest::gtest GTest::gmock
                                GTest::gtest_main)
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${T_LABELS}" ENVIRONMENT "${T_ENV}")
endfunction()

# demtrack_tests_in(<folder> LIBS <targets...>): one executable per
# <folder>/*_test.cpp, named after the file.
function(demtrack_tests_in folder)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  file(GLOB tests CONFIGURE_DEPENDS "${folder}/*_test.cpp")
  foreach(test ${tests})
    get_filename_component(name ${test} NAME_WE)
    demtrack_test(${name} SOURCES ${test} LIBS ${T_LIBS} LABELS ${T_LABELS})
  endforeach()
endfunction()

add_test(NAME layering
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/check-layering ${PROJECT_SOURCE_DIR})
# The check itself must catch a tree that breaks the rules.
add_test(NAME layering_rejects_violations
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/check-layering
          ${CMAKE_CURRENT_SOURCE_DIR}/layering/violation)
set_tests_properties(layering_rejects_violations PROPERTIES
  PASS_REGULAR_EXPRESSION "fusion/bad.hpp:3: fusion/ may not include drivers/usb_transport.hpp.*fusion/bad.hpp:4: fusion/ depends on Eigen only.*drivers/bad.cpp:2: drivers/ may not include fusion/samples.hpp.*sim/loose.hpp: not in a room of sim/.*sim/mcap/bad.hpp:2: sim/mcap/ may not include sim/motion/motion.hpp.*daemon/outputs/bad.hpp:3: daemon/outputs/ may not include daemon/station/station.hpp.*daemon/outputs/bad.hpp:4: includes daemon/outputs/missing.hpp, which is not a file")

# Every subfolder with a CMakeLists.txt is an area of its own.
file(GLOB areas LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT areas)
foreach(area ${areas})
  if(NOT area STREQUAL "fuzz" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
