# Multiprocess tests (label `multiprocess`): the real executables over Fast DDS on this host.
# Every test has its own DDS domain id (101..120), so `ctest -j` never mixes two tests, and a
# TIMEOUT. The driver kills every child it started on exit.
set(KNEECOSIM_DDS_TEST ${CMAKE_CURRENT_SOURCE_DIR}/dds_test.sh)
set(KNEECOSIM_SCENARIOS ${PROJECT_SOURCE_DIR}/scenarios)

# kneecosim_multiprocess_test(NAME DOMAIN TIMEOUT_S CASE ARGS...)
function(kneecosim_multiprocess_test name domain timeout)
  add_test(NAME multiprocess.${name}
    COMMAND bash ${KNEECOSIM_DDS_TEST} $<TARGET_FILE_DIR:kneecosim> ${KNEECOSIM_SCENARIOS}
            ${domain} ${ARGN})
  set_tests_properties(multiprocess.${name} PROPERTIES LABELS multiprocess TIMEOUT ${timeout})
endfunction()

set(SHORT --set cosim.t_end=2)
# The full paper run (10 s) over the default transport, then each transport on 2 s runs.
kneecosim_multiprocess_test(paper_full_default 101 90 compare paper default)
kneecosim_multiprocess_test(paper_shm 102 60 compare paper shm ${SHORT})
kneecosim_multiprocess_test(paper_udp 103 60 compare paper udp ${SHORT})
kneecosim_multiprocess_test(pedaling_default 104 60 compare pedaling default ${SHORT})
kneecosim_multiprocess_test(pedaling_shm 105 60 compare pedaling shm ${SHORT})
kneecosim_multiprocess_test(pedaling_udp 106 60 compare pedaling udp ${SHORT})
# Repeated runs give the same bytes.
kneecosim_multiprocess_test(paper_repeat_default 107 90 repeat paper default 3 ${SHORT})
# Started by hand, in two orders (participants first; orchestrator between them).
kneecosim_multiprocess_test(by_hand_participants_first 108 60
  by_hand "crank right-leg left-leg orchestrator" ${SHORT})
kneecosim_multiprocess_test(by_hand_mixed 109 60
  by_hand "right-leg orchestrator crank left-leg" ${SHORT})
# No hang, ever.
kneecosim_multiprocess_test(orchestrator_lost 110 60 orchestrator_lost)
kneecosim_multiprocess_test(duplicate_role 111 60 duplicate_role)
kneecosim_multiprocess_test(join_timeout 112 30 join_timeout)
kneecosim_multiprocess_test(bad_input 113 30 bad_input)
# Waveform iteration (the default) and Jacobi, byte-identical to inproc: the full pedaling run,
# Jacobi (W = 1), a window longer than tau / h (the tau link iterated), the planar leg map.
kneecosim_multiprocess_test(pedaling_full_udp 114 90 compare pedaling udp)
kneecosim_multiprocess_test(pedaling_jacobi_udp 115 90 compare pedaling udp
  --set cosim.scheme=jacobi ${SHORT})
kneecosim_multiprocess_test(pedaling_window_250_shm 116 60 compare pedaling shm
  --set cosim.window=250 ${SHORT})
kneecosim_multiprocess_test(pedaling_planar_default 117 60 compare pedaling default
  --set crank.kinematics=planar ${SHORT})
kneecosim_multiprocess_test(non_convergence 118 60 non_convergence)
# Peak resident memory of every process of a DDS run under 30 MiB (issue 19 item 9).
kneecosim_multiprocess_test(memory 120 60 memory)
# KNEECOSIM_ROUND_TRACE (dds/round_trace.h, bench/round.py's round breakdown).
kneecosim_multiprocess_test(round_trace 160 60 round_trace)
# `kneecosim run --quiet` over DDS: only the paths (domain 189).
kneecosim_multiprocess_test(quiet 189 60 quiet)
# A sweep over DDS with --jobs 2 equals a serial in-process sweep, point by point (domain 230).
add_test(NAME multiprocess.sweep_jobs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_jobs_test.sh $<TARGET_FILE:kneecosim> ${PROJECT_SOURCE_DIR} 230)
set_tests_properties(multiprocess.sweep_jobs PROPERTIES LABELS multiprocess TIMEOUT 120)
