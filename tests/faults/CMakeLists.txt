# Fault-injection tests (label `faults`): the real executables killed, interrupted, duplicated,
# mismatched, fed NaN and run side by side (docs/faults.md). Every test has its own DDS domain id
# (121..160, apart from the multiprocess tests' 101..120) so `ctest -j` never mixes two tests,
# and a TIMEOUT; the driver kills every child it started on exit.
set(KNEECOSIM_FAULTS_TEST ${CMAKE_CURRENT_SOURCE_DIR}/faults_test.sh)

# kneecosim_faults_test(NAME DOMAIN TIMEOUT_S CASE ARGS...)
function(kneecosim_faults_test name domain timeout)
  add_test(NAME faults.${name}
    COMMAND bash ${KNEECOSIM_FAULTS_TEST} $<TARGET_FILE_DIR:kneecosim> ${PROJECT_SOURCE_DIR}/scenarios
            ${domain} ${ARGN})
  # Run alone: the cases assert detection times, which a second DDS test on the same two cores
  # can stretch past the bound.
  set_tests_properties(faults.${name} PROPERTIES LABELS faults TIMEOUT ${timeout} RUN_SERIAL TRUE)
endfunction()

# 1. kill -9 of each process, right after the join and later in the run; SIGINT/SIGTERM.
kneecosim_faults_test(crash_left_leg_early 121 40 crash left-leg early)
kneecosim_faults_test(crash_left_leg_late 122 60 crash left-leg late)
kneecosim_faults_test(crash_right_leg_early 123 40 crash right-leg early)
kneecosim_faults_test(crash_right_leg_late 124 60 crash right-leg late)
kneecosim_faults_test(crash_crank_early 125 40 crash crank early)
kneecosim_faults_test(crash_crank_late 126 60 crash crank late)
kneecosim_faults_test(crash_orchestrator_early 127 40 crash orchestrator early)
kneecosim_faults_test(crash_orchestrator_late 128 60 crash orchestrator late)
kneecosim_faults_test(sigint 129 40 signal INT)
kneecosim_faults_test(sigterm 130 40 signal TERM)
# Issue 12: SIGHUP to the launcher alone, and to its process group (a closed terminal).
kneecosim_faults_test(sighup 210 40 signal HUP)
kneecosim_faults_test(sighup_group 213 40 signal HUP group)
kneecosim_faults_test(sweep_sigint 217 40 sweep_signal INT)
# 2. Joining: missing roles, a duplicate role, another build id or protocol version.
kneecosim_faults_test(join_missing 131 30 join_missing)
kneecosim_faults_test(duplicate_role 132 30 duplicate)
kneecosim_faults_test(duplicate_before_start 141 240 duplicate_before_start 20)
kneecosim_faults_test(other_build_id 133 30 identity build)
kneecosim_faults_test(other_protocol 134 30 identity protocol)
# 3. Isolation: two runs at once on one domain.
kneecosim_faults_test(isolation 135 90 isolation)
# 4. /dev/shm after 20 crash runs in a row (private /dev/shm: needs `unshare -m`, i.e. root or
# a user namespace).
kneecosim_faults_test(shm_after_crashes 136 120 shm 20)
# 5. Numerical faults: CVODE failure, injected NaN and Inf.
kneecosim_faults_test(cvode_failure 137 40 numerical cvode)
kneecosim_faults_test(nan_state 138 40 numerical nan)
kneecosim_faults_test(inf_state 139 40 numerical inf)
# 6. Output safety: an existing folder is never overwritten (a crash's partial output: above).
kneecosim_faults_test(no_overwrite 140 20 no_overwrite)
