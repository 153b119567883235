# daemon/ benchmarks: one Google Benchmark program per *_bench.cpp.
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${benches})
  get_filename_component(name ${source} NAME_WE)
  demtrack_bench(${name} SOURCES ${source} LIBS demtrack_daemon)
endforeach()
# osc_bench's baseline is liblo's encoder and reader.
target_link_libraries(osc_bench PRIVATE PkgConfig::LIBLO)
