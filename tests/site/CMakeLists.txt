# The site file and the state folder (host/site): the library's refusals, precedence and writes,
# and the real programs reading a site (docs/site.md).
add_executable(rrr_test_site test_site.cpp)
target_link_libraries(rrr_test_site PRIVATE rrr::site rrr::gtest_main)
rrr_strict(rrr_test_site)
gtest_discover_tests(rrr_test_site TEST_PREFIX site. DISCOVERY_TIMEOUT 30)
