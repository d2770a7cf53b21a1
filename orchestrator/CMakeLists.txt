add_library(kneecosim_orchestrator_core checkpoint_file.cpp run_kind.cpp participants.cpp output.cpp progress.cpp run_recorder.cpp sweep.cpp)
kneecosim_plumbing_sources(checkpoint_file.cpp run_recorder.cpp sweep.cpp main.cpp dds_run.cpp
                           launcher.cpp resume.cpp)
target_link_libraries(kneecosim_orchestrator_core
  PUBLIC kneecosim_config kneecosim_left_leg kneecosim_right_leg kneecosim_crank
         kneecosim_process nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
target_compile_definitions(kneecosim_orchestrator_core PRIVATE
  KNEECOSIM_VERSION="${PROJECT_VERSION}"
  KNEECOSIM_PYTHON="${KNEECOSIM_PYTHON}"
  KNEECOSIM_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/kneecosim_plot.py"
  KNEECOSIM_PLOT_EXECUTABLE="${PROJECT_BINARY_DIR}/app/kneecosim-plot")

# kneecosim-plot: a run's trajectory.png with PLplot, in a process of its own (PLplot exits on
# its own errors).
add_executable(kneecosim-plot trajectory_plot_main.cpp)
target_link_libraries(kneecosim-plot PRIVATE kneecosim_orchestrator_core PkgConfig::PLPLOT)
set_target_properties(kneecosim-plot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)


# DDS runs: the orchestrator's Stepper and the launcher of `kneecosim run --transport dds`.
add_library(kneecosim_dds_run dds_run.cpp launcher.cpp resume.cpp)
target_link_libraries(kneecosim_dds_run
  PUBLIC kneecosim_orchestrator_core kneecosim_dds
  PRIVATE fmt::fmt)

# The orchestrator process. Built next to the kneecosim binary, where `kneecosim run` looks.
add_executable(kneecosim-orchestrator main.cpp)
target_link_libraries(kneecosim-orchestrator PRIVATE kneecosim_dds_run CLI11::CLI11 fmt::fmt)
set_target_properties(kneecosim-orchestrator PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
add_dependencies(kneecosim-orchestrator kneecosim-plot)
