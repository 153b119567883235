# The guides in docs/ against the code (check-docs: the hardware table and
# the profiles, the calibration steps and the plans, links, commands and
# their options).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs_agree_with_the_code
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-docs
            ${PROJECT_SOURCE_DIR}/docs ${PROJECT_SOURCE_DIR} $<TARGET_FILE:demtrack>)
  # The check itself must catch docs that have drifted.
  add_test(NAME docs_check_rejects_mistakes
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-docs
            ${CMAKE_CURRENT_SOURCE_DIR}/broken ${PROJECT_SOURCE_DIR} $<TARGET_FILE:demtrack>)
  set_tests_properties(docs_check_rejects_mistakes PROPERTIES PASS_REGULAR_EXPRESSION
    "hardware.md: 5dt-ultra-14-left: PID 0x0007 not in its row.*hardware.md: no row for profile 5dt-ultra-14-right.*hardware.md: row for profile xsens-mti-usb-old, which does not exist.*calibration.md: step 'jump, 2 s': not what the program says.*calibration.md: the program's step 'Close both hands.*calibration.md: link to #nowhere: no heading 'nowhere'.*hardware.md: link to missing.md: no missing.md.*calibration.md: `demtrack calibrate --no-such-option`: not in its --help.*calibration.md: `demtrack frobnicate`: no such subcommand.*problem\\(s\\)")
  set_tests_properties(docs_agree_with_the_code docs_check_rejects_mistakes PROPERTIES LABELS docs)
endif()
