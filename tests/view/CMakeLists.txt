# The operator's view (host/view): its pure rules, each refusal against the real server, and the
# page in a real browser against the simulated system.
add_executable(rrr_test_view test_requests.cpp test_snapshot.cpp)
target_link_libraries(rrr_test_view PRIVATE rrr::view rrr::gtest_main)
rrr_strict(rrr_test_view)
gtest_discover_tests(rrr_test_view DISCOVERY_TIMEOUT 30)

# The bus without the vision service: a synthetic preview, and a counter of one channel.
add_executable(view_test_bus view_test_bus.cpp)
target_link_libraries(view_test_bus PRIVATE rrr::runtime rrr::lcmtypes rrr::vision)
rrr_strict(view_test_bus)

# Each refusal: its status and words, counted, nothing on RRR_MOVE; accepted_move_reaches_the_bus
# is the twin that shows the listener sees a command when one is let through.
foreach(case no_token stop_without_token wrong_token wrong_token_field foreign_host foreign_host_read
             cross_origin oversized_body bad_number not_finite out_of_range bad_tolerance unknown_field
             unknown_controller not_a_form read_only listens_on_loopback_only watching_needs_nothing
             accepted_move_reaches_the_bus)
  add_test(NAME view.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_view_security.sh
                   ${case} $<TARGET_FILE:rrr-view> $<TARGET_FILE:view_test_bus>)
  set_tests_properties(view.${case} PROPERTIES TIMEOUT 30)
endforeach()

# The Must-show: the page in Debian's headless Chromium, driven by Selenium, with the vision
# service's preview, and with the synthetic one (a saturated marker) instead.
foreach(preview vision synthetic)
  add_test(NAME view.browser_shows_moves_and_stops_${preview}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.sh
                   ${preview} $<TARGET_FILE_DIR:rrr-view> $<TARGET_FILE:view_test_bus>
                   ${CMAKE_CURRENT_BINARY_DIR}/screenshots_${preview})
  set_tests_properties(view.browser_shows_moves_and_stops_${preview} PROPERTIES TIMEOUT 90 ${RRR_ALONE})
endforeach()

# The same page with the controller firmware (QEMU behind rrr-serial-bridge) as the controller.
if(RRR_BUILD_MCU_IMAGE)
  get_property(rrr_view_fw GLOBAL PROPERTY RRR_MCU_FIRMWARE)
  add_test(NAME view.browser_shows_moves_and_stops_firmware
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.sh
                   firmware $<TARGET_FILE_DIR:rrr-view> $<TARGET_FILE:view_test_bus>
                   ${CMAKE_CURRENT_BINARY_DIR}/screenshots_firmware ${rrr_view_fw})
  set_tests_properties(view.browser_shows_moves_and_stops_firmware PROPERTIES TIMEOUT 120 ${RRR_ALONE})
endif()
