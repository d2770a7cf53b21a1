# DDS Security (security/): the artifacts of `security init` checked with OpenSSL (unit), and the
# same artifacts used by real Fast DDS participants in one process (integration: it opens
# sockets and waits for secure discovery).
include(GoogleTest)

add_executable(kneecosim_security_tests security_init_test.cpp)
target_link_libraries(kneecosim_security_tests
  PRIVATE kneecosim_security OpenSSL::Crypto GTest::gtest_main)
gtest_discover_tests(kneecosim_security_tests PROPERTIES LABELS unit TIMEOUT 60)

add_executable(kneecosim_security_dds_tests security_dds_test.cpp)
target_link_libraries(kneecosim_security_dds_tests
  PRIVATE kneecosim_security fastrtps fastcdr GTest::gtest_main)
gtest_discover_tests(kneecosim_security_dds_tests PROPERTIES LABELS integration TIMEOUT 90)
