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
# The drop-in packaging/README.md gives operators whose output goes beyond loopback.
add_test(NAME packaging_systemd_unit_lan_drop_in
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-unit ${packaging}/systemd/demtrackd.service
          ${packaging}/systemd/lan-receiver.conf)
add_test(NAME packaging_systemd_unit_rejects_bad
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-unit ${CMAKE_CURRENT_SOURCE_DIR}/bad/bad.service)
set_tests_properties(packaging_systemd_unit_rejects_bad PROPERTIES
  PASS_REGULAR_EXPRESSION "bad.service:6: Failed to parse protect system value.*bad.service:7: Unknown key 'NoSuchDirective'")
set_tests_properties(packaging_systemd_unit packaging_systemd_unit_lan_drop_in
  packaging_systemd_unit_rejects_bad PROPERTIES LABELS packaging SKIP_RETURN_CODE 77)
if(Python3_Interpreter_FOUND)
  # Supervision and confinement the daemon relies on (Type=notify,
  # WatchdogSec=, Restart=, IP only to loopback), and the shipped
  # configurations fit that confinement.
  set(check_supervision ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-supervision)
  set(unit ${packaging}/systemd/demtrackd.service)
  set(configs ${PROJECT_SOURCE_DIR}/daemon/config)
  add_test(NAME packaging_systemd_supervision
    COMMAND ${Python3_EXECUTABLE} ${check_supervision} ${unit}
            ${configs}/demtrackd.toml ${configs}/example-live.toml ${configs}/example-replay.toml)
  add_test(NAME packaging_systemd_supervision_lan_drop_in
    COMMAND ${Python3_EXECUTABLE} ${check_supervision} ${unit}
            ${packaging}/systemd/lan-receiver.conf ${CMAKE_CURRENT_SOURCE_DIR}/bad/lan-output.toml)
  add_test(NAME packaging_systemd_supervision_rejects_unsupervised
    COMMAND ${Python3_EXECUTABLE} ${check_supervision}
            ${CMAKE_CURRENT_SOURCE_DIR}/bad/unsupervised.service)
  set_tests_properties(packaging_systemd_supervision_rejects_unsupervised PROPERTIES
    PASS_REGULAR_EXPRESSION "unsupervised.service:5: Type=simple.*NotifyAccess=.*unsupervised.service:7: WatchdogSec=0.*unsupervised.service:8: Restart=no.*no IPAddressDeny=any.*does not cover loopback")
  add_test(NAME packaging_systemd_supervision_rejects_lan_output
    COMMAND ${Python3_EXECUTABLE} ${check_supervision} ${unit}
            ${CMAKE_CURRENT_SOURCE_DIR}/bad/lan-output.toml)
  set_tests_properties(packaging_systemd_supervision_rejects_lan_output PROPERTIES
    PASS_REGULAR_EXPRESSION "lan-output.toml:0: output.vmc\\[0\\].address = \"192.168.1.20\" is not allowed by IPAddressAllow=")
  set_tests_properties(packaging_systemd_supervision packaging_systemd_supervision_lan_drop_in
    packaging_systemd_supervision_rejects_unsupervised packaging_systemd_supervision_rejects_lan_output
    PROPERTIES LABELS packaging)
endif()

# The installed tree (DESTDIR install, prefix /usr), run away from the
# source and build trees; scripts/tiers/package does the same for the .deb.
add_test(NAME packaging_install_tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-package --install ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(packaging_install_tree PROPERTIES LABELS packaging)
