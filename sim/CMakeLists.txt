# sim/ builds on devices/ (codecs) and fusion/ (kinematics, DEM).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# zlib: crc32 for MCAP's CRC-32 checksums.
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)

# The recordings' protobuf messages (sim/recording/proto/): generated C++,
# built without our warning flags (generated code is not ours to fix) and
# included as system headers.
find_package(Protobuf REQUIRED)
set(DEMTRACK_PROTO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/recording/proto)
set(DEMTRACK_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/proto)
file(GLOB_RECURSE demtrack_protos CONFIGURE_DEPENDS RELATIVE ${DEMTRACK_PROTO_ROOT}
     ${DEMTRACK_PROTO_ROOT}/*.proto)
set(demtrack_proto_sources)
foreach(proto ${demtrack_protos})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  list(APPEND demtrack_proto_sources ${DEMTRACK_PROTO_OUT}/${stem}.pb.cc)
  list(APPEND demtrack_proto_headers ${DEMTRACK_PROTO_OUT}/${stem}.pb.h)
endforeach()
list(TRANSFORM demtrack_protos PREPEND ${DEMTRACK_PROTO_ROOT}/ OUTPUT_VARIABLE demtrack_proto_files)
add_custom_command(
  OUTPUT ${demtrack_proto_sources} ${demtrack_proto_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${DEMTRACK_PROTO_OUT}
  COMMAND protobuf::protoc -I ${DEMTRACK_PROTO_ROOT} --cpp_out=${DEMTRACK_PROTO_OUT} ${demtrack_protos}
  WORKING_DIRECTORY ${DEMTRACK_PROTO_ROOT}
  DEPENDS ${demtrack_proto_files}
  COMMENT "protoc: sim/recording/proto"
  VERBATIM)
add_library(demtrack_recording_proto STATIC ${demtrack_proto_sources})
set_target_properties(demtrack_recording_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(demtrack_recording_proto SYSTEM PUBLIC ${DEMTRACK_PROTO_OUT})
target_link_libraries(demtrack_recording_proto PUBLIC protobuf::libprotobuf)

demtrack_library(demtrack_sim ${CMAKE_CURRENT_SOURCE_DIR})
demtrack_link(demtrack_sim demtrack_devices demtrack_fusion PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
              nlohmann_json::nlohmann_json)
# PRIVATE: the protobuf types stay inside sim/recording's .cpp files.
target_link_libraries(demtrack_sim PRIVATE demtrack_recording_proto)
