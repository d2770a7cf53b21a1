# dds/bus.h against real Fast DDS participants in one process (label `integration`: it opens
# sockets and waits for discovery). DDS domain 201; the topic names carry the test's pid.
include(GoogleTest)

add_executable(kneecosim_bus_tests matched_peers_test.cpp)
target_link_libraries(kneecosim_bus_tests
  PRIVATE kneecosim_dds kneecosim_idl fastrtps fastcdr GTest::gtest_main)
gtest_discover_tests(kneecosim_bus_tests PROPERTIES LABELS integration TIMEOUT 90)
