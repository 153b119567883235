# Virtual-kernel tier (scripts/tiers/vm): GoogleTest programs that run as
# root inside a QEMU guest on Debian's kernel, against vcan, uhid and USB
# gadgets on dummy_hcd. They are registered with ctest too (label "vm"):
# on a build host every test skips with the reason (they would change the
# host kernel's state; DEMTRACK_VM_ON_HOST=1 runs them anyway); in the
# guest (DEMTRACK_VM=1) a missing kernel facility fails.
find_package(Threads REQUIRED)
add_library(demtrack_vm_support STATIC vm_env.cpp vcan.cpp uhid_device.cpp usb_gadget.cpp)
demtrack_defaults(demtrack_vm_support)
target_link_libraries(demtrack_vm_support PUBLIC GTest::gtest Threads::Threads)

file(GLOB vm_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
foreach(test ${vm_tests})
  get_filename_component(name ${test} NAME_WE)
  demtrack_test(${name} SOURCES ${test} LIBS demtrack_vm_support demtrack_drivers LABELS vm)
endforeach()
# The behaviour cases shared with the umockdev tier (tests/drivers/*_transport_cases.cpp).
target_link_libraries(vm_hid_transport_test PRIVATE demtrack_hid_transport_cases)
target_link_libraries(vm_usb_transport_test PRIVATE demtrack_usb_transport_cases)
