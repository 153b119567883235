# sim/ benchmarks: one Google Benchmark program per *_bench.cpp.
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${benches})
  get_filename_component(name ${source} NAME_WE)
  demtrack_bench(${name} SOURCES ${source} LIBS demtrack_sim)
endforeach()

# `demtrack sim --motion` as a whole (daemon/cli) on a dev clip from
# <root>/../shared, never copied into the project.
target_link_libraries(sim_motion_bench PRIVATE demtrack_daemon)
