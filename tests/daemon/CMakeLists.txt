# daemon/ suites: one executable per *_test.cpp.
demtrack_tests_in(${CMAKE_CURRENT_SOURCE_DIR} LIBS demtrack_daemon LABELS daemon)

# VMC/OSC conformance: datagrams from our encoder decoded by osc.js, an
# independent OSC implementation (test-only npm package; scripts/install-npm-tools).
add_executable(vmc_conformance_writer ${CMAKE_CURRENT_SOURCE_DIR}/vmc_conformance_writer.cpp)
demtrack_defaults(vmc_conformance_writer)
target_link_libraries(vmc_conformance_writer PRIVATE demtrack_daemon PkgConfig::LIBLO)
add_test(NAME vmc_osc_conformance
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vmc-osc-conformance/run.sh
          $<TARGET_FILE:vmc_conformance_writer> ${CMAKE_CURRENT_BINARY_DIR}/vmc-osc-conformance)
set_tests_properties(vmc_osc_conformance PROPERTIES LABELS "daemon;conformance" SKIP_RETURN_CODE 77 TIMEOUT 120)

# The live view in Debian's chromium (headless, over the DevTools protocol):
# tests/daemon/view-browser/check.mjs. Skips without node, playwright-core
# or chromium, except under CI=true (scripts/install-deps installs them).
add_test(NAME view_browser
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/view-browser/run.sh
          $<TARGET_FILE:demtrackd> $<TARGET_FILE:demtrack> ${CMAKE_CURRENT_BINARY_DIR}/view-browser)
set_tests_properties(view_browser PROPERTIES LABELS "daemon;browser" SKIP_RETURN_CODE 77 TIMEOUT 120)

# Recordings as Foxglove reads them: every channel of a `demtrack sim`
# session and of a live demtrackd station decoded by @mcap/core and
# protobufjs from the files' own schemas, foxglove.* compared with
# @foxglove/schemas (test-only npm packages in tests/sim/mcap-conformance).
add_test(NAME recording_encodings
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sim/mcap-conformance/run-encodings.sh
          $<TARGET_FILE:demtrack> $<TARGET_FILE:demtrackd> ${CMAKE_CURRENT_BINARY_DIR}/recording-encodings)
set_tests_properties(recording_encodings PROPERTIES LABELS "daemon;conformance" SKIP_RETURN_CODE 77 TIMEOUT 120)

# Suites that read what the VMC output sent do so with liblo
# (liblo_osc_reader.hpp), a third-party OSC reader.
foreach(t osc_liblo_conformance_test osc_message_test vmc_sink_test e2e_vmc_test
          demtrackd_stall_test hips_height_test)
  target_link_libraries(${t} PRIVATE PkgConfig::LIBLO)
endforeach()

# Process-level suites run the real programs: their paths as compile
# definitions, and the programs built first.
foreach(t sigkill_recording_test demtrackd_config_errors_test sigpipe_test
          demtrackd_notify_test demtrackd_stall_test demtrackd_recording_test
          long_work_feedback_test user_messages_test calibrate_beside_daemon_test)
  if(TARGET ${t})
    target_compile_definitions(${t} PRIVATE DEMTRACK_CLI_PATH="$<TARGET_FILE:demtrack>"
                                            DEMTRACKD_PATH="$<TARGET_FILE:demtrackd>")
    add_dependencies(${t} demtrack demtrackd)
  endif()
endforeach()

# `demtrack export-csv` read back by python's csv module, an independent
# parser (python3 is in scripts/install-deps).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME export_csv_python_check
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/export-csv-check.py
            $<TARGET_FILE:demtrack> ${CMAKE_CURRENT_BINARY_DIR}/export-csv-check)
  set_tests_properties(export_csv_python_check PROPERTIES LABELS daemon TIMEOUT 120)
endif()

# demtrackd's status view in a real terminal (tmux, scripts/install-deps):
# it fits 60x20, 80x24 and 160x50 and log lines stay above it.
add_test(NAME status_view_tmux
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/status-view-tmux/run.sh
          $<TARGET_FILE:demtrackd> ${CMAKE_CURRENT_BINARY_DIR}/status-view-tmux)
set_tests_properties(status_view_tmux PROPERTIES LABELS daemon SKIP_RETURN_CODE 77 TIMEOUT 120)

# DDS: an independent ROS 2-style subscriber (ros2_wire_subscriber.cpp)
# built from the test's own copy of ROS 2's message definitions
# (ros2_idl/, compiled with Debian's idlc) and linked with Cyclone only,
# never with our types; the process-level DDS suites run it against
# demtrackd.
if(TARGET demtrack_dds_types)
  find_package(CycloneDDS CONFIG REQUIRED)  # its targets are local to each directory
  set(ros2_idl_dir ${CMAKE_CURRENT_SOURCE_DIR}/ros2_idl)
  file(GLOB_RECURSE ros2_idl_files CONFIGURE_DEPENDS ${ros2_idl_dir}/*.idl)
  idlc_generate(TARGET ros2_test_idl FILES ${ros2_idl_files} BASE_DIR ${ros2_idl_dir}
                INCLUDES ${ros2_idl_dir} DEFAULT_EXTENSIBILITY final)
  add_library(ros2_test_types STATIC)  # the generated C, without our warning flags
  target_link_libraries(ros2_test_types PRIVATE ros2_test_idl PUBLIC CycloneDDS::ddsc)
  target_include_directories(ros2_test_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  add_executable(ros2_wire_subscriber ${CMAKE_CURRENT_SOURCE_DIR}/ros2_wire_subscriber.cpp)
  demtrack_defaults(ros2_wire_subscriber)
  target_link_libraries(ros2_wire_subscriber PRIVATE ros2_test_types)
  target_compile_definitions(dds_stations_test PRIVATE DEMTRACK_CLI_PATH="$<TARGET_FILE:demtrack>"
    DEMTRACKD_PATH="$<TARGET_FILE:demtrackd>"
    ROS2_WIRE_SUBSCRIBER_PATH="$<TARGET_FILE:ros2_wire_subscriber>")
  add_dependencies(dds_stations_test demtrack demtrackd ros2_wire_subscriber)
endif()

# The DDS output's default scope across a veth pair between two private
# network namespaces (dds-network-scope/run.sh; skipped without
# unprivileged user namespaces).
if(TARGET demtrack_dds_types)
  add_test(NAME dds_network_scope
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dds-network-scope/run.sh $<TARGET_FILE:demtrackd>
            $<TARGET_FILE:demtrack> ${CMAKE_CURRENT_BINARY_DIR}/dds-network-scope)
  set_tests_properties(dds_network_scope PROPERTIES LABELS daemon SKIP_RETURN_CODE 77 TIMEOUT 60)
endif()
