# packaging/: what `cmake --install` puts where, and the Debian package
# (`cmake --build --preset release --target package`, CPack). The layout
# is the one devices/install_location.hpp finds at run time:
#   /usr/bin/{demtrackd,demtrack}
#   /usr/share/demtrack/{profiles,dbc}     profiles find "../dbc/…" beside them
#   /etc/demtrack/demtrackd.toml           the default configuration (a conffile)
#   /usr/lib/{udev/rules.d,systemd/system,sysusers.d,tmpfiles.d}
#   /usr/share/doc/demtrack                READMEs and example configurations
include(GNUInstallDirs)

install(TARGETS demtrackd demtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

file(GLOB profiles CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/devices/profiles/*.toml)
install(FILES ${profiles} DESTINATION ${CMAKE_INSTALL_DATADIR}/demtrack/profiles)
file(GLOB dbcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/devices/dbc/*.dbc)
install(FILES ${dbcs} DESTINATION ${CMAKE_INSTALL_DATADIR}/demtrack/dbc)
# The live view's page (daemon/view/page/); three.js comes from libjs-three.
file(GLOB view_page CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/daemon/view/page/*)
install(FILES ${view_page} DESTINATION ${CMAKE_INSTALL_DATADIR}/demtrack/view)

# PREFIX/etc, but a prefix that ends in /usr (the FHS's /usr, CPack's
# staging root/usr) has its configuration beside it in ../etc: /etc for
# /usr, as devices/install_location.hpp looks for it. Decided when
# installing: CPack and `cmake --install --prefix P` choose the prefix then.
install(CODE "
  if(CMAKE_INSTALL_PREFIX MATCHES \"(^|/)usr/?$\")
    get_filename_component(demtrack_root \"\${CMAKE_INSTALL_PREFIX}\" DIRECTORY)
    string(REGEX REPLACE \"/$\" \"\" demtrack_root \"\${demtrack_root}\")
    set(demtrack_etc \"\${demtrack_root}/etc/demtrack\")
  else()
    set(demtrack_etc \"\${CMAKE_INSTALL_PREFIX}/etc/demtrack\")
  endif()
  file(INSTALL DESTINATION \"\${demtrack_etc}\" TYPE FILE
       FILES \"${PROJECT_SOURCE_DIR}/daemon/config/demtrackd.toml\")
")

install(FILES udev/70-demtrack.rules DESTINATION lib/udev/rules.d)
install(FILES systemd/demtrackd.service DESTINATION lib/systemd/system)
install(FILES sysusers/demtrack.conf DESTINATION lib/sysusers.d)
install(FILES tmpfiles/demtrack.conf DESTINATION lib/tmpfiles.d)

set(doc ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${doc})
install(FILES README.md DESTINATION ${doc} RENAME service.md)
install(FILES ${PROJECT_SOURCE_DIR}/daemon/config/README.md DESTINATION ${doc} RENAME configuration.md)
install(FILES ${PROJECT_SOURCE_DIR}/devices/profiles/README.md DESTINATION ${doc} RENAME profiles.md)
file(GLOB guides CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${guides} DESTINATION ${doc})
file(GLOB examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/daemon/config/example-*.toml)
install(FILES ${examples} DESTINATION ${doc}/examples)

# The Debian package.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME demtrack)
set(CPACK_PACKAGE_VENDOR demtrack)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "hand and arm tracking daemon for training simulators")
set(CPACK_PACKAGE_DESCRIPTION
    "demtrackd reads 5DT data gloves and Xsens/HID/CAN IMU trackers, fuses them into joint poses in the dual exponential map and streams them over VMC, the DEM stream and DDS.")
set(CPACK_PACKAGE_CONTACT "demtrack maintainers <demtrack@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, udev")
# The live view's page loads three.js from /usr/share/javascript/three.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libjs-three")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
