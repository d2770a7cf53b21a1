# Multi-host tests (label `multihost`): each process in its own network namespace with its own
# /dev/shm, joined by veth pairs and a bridge (tests/multihost/multihost_test.sh). Needs root and
# `ip netns`; skipped (exit 77) otherwise. Namespaces isolate the network, but each test still
# has its own domain id.
function(kneecosim_multihost_test name domain timeout)
  add_test(NAME multihost.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh $<TARGET_FILE_DIR:kneecosim>
            ${PROJECT_SOURCE_DIR}/scenarios ${domain} ${ARGN})
  set_tests_properties(multihost.${name} PROPERTIES
    LABELS multihost TIMEOUT ${timeout} SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endfunction()

# The full 10 s paper run with multicast discovery; 2 s runs for the others.
kneecosim_multihost_test(multicast 221 90 multicast)
kneecosim_multihost_test(discovery_server 222 90 server --set cosim.t_end=2)
kneecosim_multihost_test(secure 223 90 secure --set cosim.t_end=2)
