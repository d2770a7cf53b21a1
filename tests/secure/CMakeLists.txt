# DDS Security with the real executables on loopback (label `secure`), domain ids 181-188 (one per
# test, so `ctest -j` never mixes two tests; 191-198: the secured half of a test with an unsecured
# control, secure_test.sh use_secured_domain). The driver kills every child it started on exit.
include(GoogleTest)

# The topic table is the protocol's, and security's access table is the topic table.
add_executable(kneecosim_topic_access_tests topic_access_test.cpp)
target_link_libraries(kneecosim_topic_access_tests
  PRIVATE kneecosim_dds kneecosim_security kneecosim_idl fastrtps fastcdr GTest::gtest_main)
target_include_directories(kneecosim_topic_access_tests PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(kneecosim_topic_access_tests PROPERTIES LABELS unit TIMEOUT 60)

# An intruder: plain (or other-CA) Fast DDS participant that tries to read or inject samples.
add_executable(kneecosim_rogue_participant rogue_participant.cpp)
target_link_libraries(kneecosim_rogue_participant PRIVATE kneecosim_security kneecosim_idl fastrtps fastcdr)

set(KNEECOSIM_SECURE_TEST ${CMAKE_CURRENT_SOURCE_DIR}/secure_test.sh)
# kneecosim_secure_test(NAME DOMAIN TIMEOUT_S)
function(kneecosim_secure_test name domain timeout)
  add_test(NAME secure.${name}
    COMMAND bash ${KNEECOSIM_SECURE_TEST} $<TARGET_FILE_DIR:kneecosim>
            $<TARGET_FILE:kneecosim_rogue_participant> ${PROJECT_SOURCE_DIR}/scenarios ${domain}
            ${name})
  set_tests_properties(secure.${name} PROPERTIES LABELS secure TIMEOUT ${timeout})
endfunction()

kneecosim_secure_test(same_bytes 181 150)
kneecosim_secure_test(no_certificate_cannot_join 182 60)
kneecosim_secure_test(no_certificate_cannot_read 183 150)
kneecosim_secure_test(no_certificate_cannot_inject 184 200)
kneecosim_secure_test(other_ca_refused 185 60)
kneecosim_secure_test(wrong_role_refused 186 60)
kneecosim_secure_test(discovery_server 187 60)
kneecosim_secure_test(discovery_server_auto 188 60)
# Issue 12: the watch commands on secured and Discovery Server runs (domains 211, 212).
kneecosim_secure_test(observer_watch 211 150)
kneecosim_secure_test(watch_discovery_server 212 90)
