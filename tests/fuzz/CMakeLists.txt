# libFuzzer targets (the 'fuzz' preset, clang): one per *_fuzz.cpp, linked
# against every project library so a target can reach any parser.
# scripts/tiers/fuzz builds and runs each briefly on its seed corpus
# (tests/fuzz/corpus/<target>/).
file(GLOB targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(source ${targets})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  demtrack_defaults(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE demtrack_sim demtrack_devices demtrack_fusion demtrack_client
                                        demtrack_source_root)
endforeach()

# The view's routing is one standard-library source of daemon/: compiled
# into its target alone rather than linking the daemon (civetweb, DDS).
target_sources(view_request_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/daemon/view/view_request.cpp)
