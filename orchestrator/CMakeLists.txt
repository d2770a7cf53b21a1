add_library(kneecosim_orchestrator_core participants.cpp output.cpp progress.cpp run_recorder.cpp sweep.cpp)
target_link_libraries(kneecosim_orchestrator_core
  PUBLIC kneecosim_config kneecosim_left_leg kneecosim_right_leg kneecosim_crank
         nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
target_compile_definitions(kneecosim_orchestrator_core PRIVATE
  KNEECOSIM_VERSION="${PROJECT_VERSION}"
  KNEECOSIM_PYTHON="${KNEECOSIM_PYTHON}"
  KNEECOSIM_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/kneecosim_plot.py")
