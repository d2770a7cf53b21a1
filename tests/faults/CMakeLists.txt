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

# 7. Restarts, checkpoints and resume (tests/faults/restart_test.sh): participants killed and
# replaced, the orchestrator killed and the run resumed, kills inside a checkpoint write,
# refused resumes and replacements; every completed run byte-identical to an uninterrupted
# in-process run. Domains 142..157.
set(KNEECOSIM_RESTART_TEST ${CMAKE_CURRENT_SOURCE_DIR}/restart_test.sh)

# kneecosim_restart_test(NAME DOMAIN TIMEOUT_S CASE ARGS...)
function(kneecosim_restart_test name domain timeout)
  add_test(NAME faults.${name}
    COMMAND bash ${KNEECOSIM_RESTART_TEST} $<TARGET_FILE_DIR:kneecosim> ${PROJECT_SOURCE_DIR}/scenarios
            ${domain} ${ARGN})
  set_tests_properties(faults.${name} PROPERTIES LABELS faults TIMEOUT ${timeout} RUN_SERIAL TRUE)
endfunction()

# kill -9 of each participant at a random row (SEED; two per role, an early and a late row):
# one restart, same bytes.
kneecosim_restart_test(restart_left_leg_1 142 40 kill left-leg 1)
kneecosim_restart_test(restart_left_leg_2 143 40 kill left-leg 13)
kneecosim_restart_test(restart_right_leg_1 144 40 kill right-leg 15)
kneecosim_restart_test(restart_right_leg_2 145 40 kill right-leg 11)
kneecosim_restart_test(restart_crank_1 146 40 kill crank 9)
kneecosim_restart_test(restart_crank_2 147 40 kill crank 18)
kneecosim_restart_test(restart_two_kills 148 45 two_kills left-leg crank 7)
kneecosim_restart_test(restarts_used_up 149 45 keeps_dying right-leg)
kneecosim_restart_test(resume_after_orchestrator_kill 150 45 orchestrator_resume)
kneecosim_restart_test(kill_in_checkpoint 151 60 kill_in_checkpoint)
kneecosim_restart_test(resume_inproc_kill 152 30 inproc_resume 8)
kneecosim_restart_test(resume_refusals 153 40 resume_refusals)
kneecosim_restart_test(hand_replacement 154 40 hand_replacement crank)
kneecosim_restart_test(replacement_other_build 155 45 other_build right-leg)
kneecosim_restart_test(rejoin_timeout 156 40 rejoin_timeout left-leg)
# Issue 10 item 4: a duplicate that comes during the run is refused and named.
kneecosim_restart_test(late_duplicate 159 40 late_duplicate)
# /dev/shm after two runs with a restart each, --dds-transport default (private /dev/shm: needs
# `unshare -m`; skipped without it).
kneecosim_restart_test(shm_after_restarts 157 90 shm)
set_tests_properties(faults.shm_after_restarts PROPERTIES SKIP_RETURN_CODE 77)

# 8. Load (tests/faults/load_test.sh): eight paced pedaling runs at once on domain 158, one
# participant of two of them (two roles) killed and replaced: each byte-identical to inproc,
# exactly the two restarts in run.json, no process left. About 100 s.
add_test(NAME faults.load_eight_runs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/load_test.sh $<TARGET_FILE_DIR:kneecosim>
          ${PROJECT_SOURCE_DIR}/scenarios 158)
set_tests_properties(faults.load_eight_runs PROPERTIES LABELS faults TIMEOUT 240 RUN_SERIAL TRUE)
