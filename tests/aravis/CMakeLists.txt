# Tests of host/vision_aravis on Aravis' fake cameras: the in-process Fake (no network at all:
# GigEVision and USB3Vision are disabled first) and ArvGvFakeCamera serving real GigE Vision
# packets, only ever inside a private network namespace that the test makes for itself.
add_library(rrr_aravis_test_plate STATIC led_plate.cpp)
target_link_libraries(rrr_aravis_test_plate PUBLIC rrr::vision rrr::vision_aravis rrr::vision_node rrr::runtime PkgConfig::ARAVIS)
target_include_directories(rrr_aravis_test_plate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
rrr_strict(rrr_aravis_test_plate)

add_executable(rrr_test_aravis_fake test_aravis_fake.cpp)
target_link_libraries(rrr_test_aravis_fake PRIVATE rrr::vision_aravis rrr_aravis_test_plate rrr::runtime rrr::gtest_main)
rrr_strict(rrr_test_aravis_fake)
gtest_discover_tests(rrr_test_aravis_fake TEST_PREFIX aravis. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# The no-allocation-per-frame promise, counted by tests/vision's alloc_counter: its own binary.
add_executable(rrr_test_aravis_alloc test_aravis_alloc.cpp)
target_link_libraries(rrr_test_aravis_alloc PRIVATE rrr::vision_aravis rrr_test_alloc_counter PkgConfig::ARAVIS rrr::gtest_main)
rrr_strict(rrr_test_aravis_alloc)
gtest_discover_tests(rrr_test_aravis_alloc TEST_PREFIX aravis. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# ArvGvFakeCamera on lo, inside the private namespace scripts/in_netns.sh makes (the tests also
# refuse to run anywhere else). One ctest entry per test, each its own namespace.
add_executable(rrr_test_aravis_gv test_aravis_gv.cpp)
target_link_libraries(rrr_test_aravis_gv PRIVATE rrr::vision_aravis rrr_aravis_test_plate rrr_test_alloc_counter rrr::gtest_main)
rrr_strict(rrr_test_aravis_gv)
foreach(t Mono8PoseWithinOneMicrometreOverGvsp Mono16PoseWithinOneMicrometreOverGvsp NoAllocationPerFrameOverGvsp
          OnePercentPacketLossNeverGivesAWrongPose TenPercentPacketLossNeverGivesAWrongPose
          CameraStoppedAndStartedAgainIsReopened ControlLostIsSeenWithoutTheWatchdog)
  add_test(NAME aravis_gv.${t}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_aravis_gv> --gtest_filter=GvFake.${t})
  set_tests_properties(aravis_gv.${t} PROPERTIES TIMEOUT 60)
endforeach()

# The camera in one namespace, AravisSource in another, joined by a veth pair with jumbo frames
# (closer to a real NIC than lo: two network stacks, a real MTU, broadcast).
add_executable(rrr_aravis_fake_gv_server fake_gv_server.cpp)
target_link_libraries(rrr_aravis_fake_gv_server PRIVATE rrr_aravis_test_plate)
rrr_strict(rrr_aravis_fake_gv_server)
add_test(NAME aravis_gv.veth_two_namespaces
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_gv_veth.sh
                 $<TARGET_FILE:rrr_aravis_fake_gv_server> $<TARGET_FILE:rrr_test_aravis_gv>)
set_tests_properties(aravis_gv.veth_two_namespaces PROPERTIES TIMEOUT 60)

# Arrival-to-pose through AravisSource beside the measurement alone (not in ctest).
add_executable(rrr_bench_aravis bench_aravis.cpp)
target_link_libraries(rrr_bench_aravis PRIVATE rrr::vision_aravis rrr_aravis_test_plate rrr::runtime benchmark::benchmark)
set_source_files_properties(bench_aravis.cpp PROPERTIES COMPILE_OPTIONS "-O3")
rrr_strict(rrr_bench_aravis)
