# daemon/ wires everything together: demtrackd and the demtrack CLI.
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# The live view's HTTP + WebSocket server (daemon/view/README.md says why
# civetweb). Debian's civetweb-config.cmake names a /usr/bin/civetweb the
# -dev package does not ship, so the library is found by hand.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(demtrack_civetweb INTERFACE)
target_include_directories(demtrack_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(demtrack_civetweb INTERFACE ${CIVETWEB_LIBRARY})

demtrack_library(demtrack_daemon ${CMAKE_CURRENT_SOURCE_DIR})
demtrack_link(demtrack_daemon demtrack_sim demtrack_devices demtrack_drivers
              demtrack_fusion demtrack_client CLI11::CLI11 spdlog::spdlog PkgConfig::TOMLPP
              nlohmann_json::nlohmann_json demtrack_civetweb)

# systemd supervision (daemon/process/service_notify.hpp): sd_notify when
# libsystemd is found (scripts/install-deps installs libsystemd-dev);
# without it the notifications are no-ops.
pkg_check_modules(LIBSYSTEMD IMPORTED_TARGET libsystemd)
if(LIBSYSTEMD_FOUND)
  demtrack_link(demtrack_daemon PkgConfig::LIBSYSTEMD)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/process/service_notify.cpp PROPERTIES
    COMPILE_DEFINITIONS "DEMTRACK_HAVE_SYSTEMD=1")
  message(STATUS "demtrack: systemd notification (sd_notify) enabled")
else()
  message(STATUS "demtrack: systemd notification disabled (libsystemd not found)")
endif()

# Cyclone DDS output (daemon/outputs/dds/dds_sink.cpp): only when the package is found;
# without it the daemon builds and make_dds_sink() says so. The IDL's
# generated C is a library of its own, built without our warning flags:
# ROS 2's message types (ros2_msgs.idl) and ours beside them.
option(DEMTRACK_WITH_DDS "Build the Cyclone DDS output when CycloneDDS is found" ON)
if(DEMTRACK_WITH_DDS)
  find_package(CycloneDDS CONFIG QUIET)
endif()
if(DEMTRACK_WITH_DDS AND CycloneDDS_FOUND)
  idlc_generate(TARGET demtrack_dds_idl
                FILES ${CMAKE_CURRENT_SOURCE_DIR}/outputs/dds/ros2_msgs.idl
                      ${CMAKE_CURRENT_SOURCE_DIR}/outputs/dds/demtrack_msgs.idl
                INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/outputs/dds
                DEFAULT_EXTENSIBILITY final)
  add_library(demtrack_dds_types STATIC)
  set_target_properties(demtrack_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # PRIVATE: the generated sources compile here once, not in every consumer.
  target_link_libraries(demtrack_dds_types PRIVATE demtrack_dds_idl PUBLIC CycloneDDS::ddsc)
  target_include_directories(demtrack_dds_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  demtrack_link(demtrack_daemon demtrack_dds_types)
  target_compile_definitions(demtrack_daemon PUBLIC DEMTRACK_HAVE_CYCLONEDDS=1)
  message(STATUS "demtrack: Cyclone DDS output enabled")
else()
  message(STATUS "demtrack: Cyclone DDS output disabled (CycloneDDS not found or DEMTRACK_WITH_DDS=OFF)")
endif()

# Every daemon/cli/<name>_main.cpp is a program called <name>.
file(GLOB mains CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/*_main.cpp")
foreach(main ${mains})
  get_filename_component(stem ${main} NAME_WE)
  string(REGEX REPLACE "_main$" "" program ${stem})
  add_executable(${program} ${main})
  demtrack_defaults(${program})
  target_link_libraries(${program} PRIVATE demtrack_daemon)
endforeach()
