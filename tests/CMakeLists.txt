include(GoogleTest)

# Unit: pure functions and small classes.
add_executable(kneecosim_unit_tests
  unit/torque_drive_test.cpp unit/crank_knee_test.cpp unit/cvode_integrator_test.cpp
  unit/scenario_loader_test.cpp unit/runtime_test.cpp
  unit/one_step_integrator_test.cpp unit/core_test.cpp unit/run_kind_test.cpp)
target_link_libraries(kneecosim_unit_tests PRIVATE kneecosim_orchestrator_core GTest::gtest_main)
gtest_discover_tests(kneecosim_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# Integration: the participants co-simulated over the in-process bus.
add_executable(kneecosim_integration_tests integration/cosim_test.cpp)
target_link_libraries(kneecosim_integration_tests PRIVATE kneecosim_orchestrator_core GTest::gtest_main fmt::fmt)
target_compile_definitions(kneecosim_integration_tests PRIVATE KNEECOSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(kneecosim_integration_tests PROPERTIES LABELS integration TIMEOUT 120)

# Long: a 1000 s ride on both pedal maps (about 15 s), its own label.
add_executable(kneecosim_long_tests integration/long_ride_test.cpp)
target_link_libraries(kneecosim_long_tests PRIVATE kneecosim_orchestrator_core GTest::gtest_main fmt::fmt)
target_compile_definitions(kneecosim_long_tests PRIVATE KNEECOSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(kneecosim_long_tests PROPERTIES LABELS long TIMEOUT 300)

# The command line as a user runs it: outputs, bad input, refusal to overwrite.
add_test(NAME cli_inproc
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_test.sh $<TARGET_FILE:kneecosim> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_inproc PROPERTIES LABELS integration TIMEOUT 300)

# Every option of every command: NaN, infinities, garbage and out-of-range values refused in one
# line, exit 2, nothing written; the messages of issue 19 item 2 (tests/integration/options_test.py).
add_test(NAME options
  COMMAND ${KNEECOSIM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/options_test.py $<TARGET_FILE_DIR:kneecosim> ${PROJECT_SOURCE_DIR})
set_tests_properties(options PROPERTIES LABELS integration TIMEOUT 300)

# A stop signal ends a paced run within 1 s at any pace, in process and over DDS (domain 119).
add_test(NAME pace_stop_inproc
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/pace_stop_test.sh $<TARGET_FILE_DIR:kneecosim> ${PROJECT_SOURCE_DIR} inproc 0)
set_tests_properties(pace_stop_inproc PROPERTIES LABELS integration TIMEOUT 120)
add_test(NAME multiprocess.pace_stop_dds
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/pace_stop_test.sh $<TARGET_FILE_DIR:kneecosim> ${PROJECT_SOURCE_DIR} dds 119)
set_tests_properties(multiprocess.pace_stop_dds PROPERTIES LABELS multiprocess TIMEOUT 180)

# `kneecosim animate`: video length and frame count (ffprobe), bad input.
add_test(NAME animate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/animate_test.sh $<TARGET_FILE:kneecosim> ${PROJECT_SOURCE_DIR})
set_tests_properties(animate PROPERTIES LABELS integration TIMEOUT 180)

# The docs: no dead link or anchor in README.md and docs/, no comment naming a place that is not
# there (scripts/check-docs.sh), and the checker failing on each kind of problem.
add_test(NAME check_docs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_docs_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(check_docs PROPERTIES LABELS unit TIMEOUT 60)

add_test(NAME plot_script
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_script_test.sh ${PROJECT_SOURCE_DIR}/tools/kneecosim_plot.py)
set_tests_properties(plot_script PROPERTIES LABELS unit TIMEOUT 120)

add_subdirectory(security)
add_subdirectory(bus)
add_subdirectory(multiprocess)
add_subdirectory(inspect)
add_subdirectory(dashboard)
add_subdirectory(faults)
add_subdirectory(secure)
add_subdirectory(multihost)
