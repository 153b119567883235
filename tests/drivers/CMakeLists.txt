# drivers/ suites. Plain suites (*_test.cpp) link the drivers library;
# umockdev suites (*_umockdev_test.cpp) also link umockdev/glib and re-exec
# themselves under libumockdev-preload (see umockdev_env.hpp).
file(GLOB plain CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER plain EXCLUDE REGEX "_umockdev_test\\.cpp$")
foreach(test ${plain})
  get_filename_component(name ${test} NAME_WE)
  demtrack_test(drivers_${name} SOURCES ${test} LIBS demtrack_drivers LABELS drivers)
endforeach()

# The transports' behaviour tests, written once over a testbed interface
# (hid_testbed.hpp, usb_testbed.hpp) and linked into both the umockdev
# suites here and the virtual-kernel ones (tests/vm/). Object libraries:
# nothing references the tests' registrations, so an archive would drop them.
foreach(transport hid usb)
  add_library(demtrack_${transport}_transport_cases OBJECT
    ${CMAKE_CURRENT_SOURCE_DIR}/${transport}_transport_cases.cpp)
  demtrack_defaults(demtrack_${transport}_transport_cases)
  target_link_libraries(demtrack_${transport}_transport_cases PUBLIC demtrack_drivers GTest::gtest)
endforeach()

pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0 glib-2.0 gobject-2.0)
if(UMOCKDEV_FOUND)
  file(GLOB umock CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_umockdev_test.cpp)
  foreach(test ${umock})
    get_filename_component(name ${test} NAME_WE)
    string(REPLACE "_umockdev_test" "" transport ${name})
    demtrack_test(drivers_${name}
      SOURCES ${test} ${CMAKE_CURRENT_SOURCE_DIR}/umockdev_env.cpp
      LIBS demtrack_drivers PkgConfig::UMOCKDEV ${CMAKE_DL_LIBS}
           demtrack_${transport}_transport_cases
      LABELS drivers)
  endforeach()
else()
  message(WARNING "umockdev-1.0 not found: tier-1 HID/USB mock tests are skipped")
endif()
