# Inspection tests (label `multiprocess`): `topics`, `echo`, `hz` and `record` against a real
# `kneecosim run` over Fast DDS on this host. Each test has its own DDS domain id (161..180) and
# a TIMEOUT; the driver reaps every child it started.
add_executable(kneecosim-inspect-test inspect_main.cpp)
target_link_libraries(kneecosim-inspect-test PRIVATE kneecosim_inspect_commands fmt::fmt)

set(KNEECOSIM_INSPECT_TEST ${CMAKE_CURRENT_SOURCE_DIR}/inspect_test.sh)

# kneecosim_inspect_test(NAME DOMAIN TIMEOUT_S CASE ARGS...)
function(kneecosim_inspect_test name domain timeout)
  add_test(NAME inspect.${name}
    COMMAND bash ${KNEECOSIM_INSPECT_TEST} $<TARGET_FILE_DIR:kneecosim>
            $<TARGET_FILE:kneecosim-inspect-test> ${PROJECT_SOURCE_DIR}/scenarios ${domain} ${ARGN})
  set_tests_properties(inspect.${name} PROPERTIES LABELS multiprocess TIMEOUT ${timeout})
endfunction()

kneecosim_inspect_test(topics 161 60 topics)
kneecosim_inspect_test(echo 162 60 echo)
kneecosim_inspect_test(hz 163 60 hz)
kneecosim_inspect_test(record 164 90 record default)
kneecosim_inspect_test(record_udp 165 90 record udp)
kneecosim_inspect_test(bad_input 166 30 bad_input)
kneecosim_inspect_test(hz_silent 214 40 hz_silent)
