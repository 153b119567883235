# sim/ suites: one executable per *_test.cpp.
# demtrack_recording_proto: mcap_recording_test parses the messages with the generated types.
demtrack_tests_in(${CMAKE_CURRENT_SOURCE_DIR} LIBS demtrack_sim demtrack_recording_proto LABELS sim)

# MCAP conformance: files from our writer read by the reference TypeScript
# reader (@mcap/core, test-only npm packages; scripts/install-npm-tools).
add_executable(mcap_conformance_writer ${CMAKE_CURRENT_SOURCE_DIR}/mcap_conformance_writer.cpp)
demtrack_defaults(mcap_conformance_writer)
target_link_libraries(mcap_conformance_writer PRIVATE demtrack_sim)
add_test(NAME mcap_conformance
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap-conformance/run.sh
          $<TARGET_FILE:mcap_conformance_writer> ${CMAKE_CURRENT_BINARY_DIR}/mcap-conformance)
set_tests_properties(mcap_conformance PROPERTIES LABELS "sim;conformance" SKIP_RETURN_CODE 77 TIMEOUT 120)
