# packaging/: udev rules and the systemd unit are checked statically.
find_package(Python3 COMPONENTS Interpreter)
set(packaging ${PROJECT_SOURCE_DIR}/packaging)
if(Python3_Interpreter_FOUND)
  add_test(NAME packaging_udev_rules
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-udev-rules
            ${packaging}/udev/70-demtrack.rules)
  # The check itself must catch broken rules.
  add_test(NAME packaging_udev_rules_rejects_bad
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-udev-rules
            ${CMAKE_CURRENT_SOURCE_DIR}/bad/bad.rules)
  set_tests_properties(packaging_udev_rules_rejects_bad PROPERTIES
    PASS_REGULAR_EXPRESSION "bad.rules:2: ATTRS\\{idVendor\\} \"5D70\" is not 4 lowercase hex.*bad.rules:3: device rules grant GROUP=\"demtrack\" MODE=\"0660\".*bad.rules:3: device rules add TAG\\+=\"uaccess\".*bad.rules:4: SUBSYSTEM cannot be assigned.*bad.rules:5: cannot parse rule.*bad.rules:4: GOTO \"nowhere\" has no LABEL")
  set_tests_properties(packaging_udev_rules packaging_udev_rules_rejects_bad PROPERTIES LABELS packaging)
endif()
add_test(NAME packaging_systemd_unit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-unit ${packaging}/systemd/demtrackd.service)
add_test(NAME packaging_systemd_unit_rejects_bad
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-unit ${CMAKE_CURRENT_SOURCE_DIR}/bad/bad.service)
set_tests_properties(packaging_systemd_unit_rejects_bad PROPERTIES
  PASS_REGULAR_EXPRESSION "bad.service:6: Failed to parse protect system value.*bad.service:7: Unknown key 'NoSuchDirective'")
set_tests_properties(packaging_systemd_unit packaging_systemd_unit_rejects_bad PROPERTIES
  LABELS packaging SKIP_RETURN_CODE 77)

# The installed tree (DESTDIR install, prefix /usr), run away from the
# source and build trees; scripts/tiers/package does the same for the .deb.
add_test(NAME packaging_install_tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-package --install ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(packaging_install_tree PROPERTIES LABELS packaging)
