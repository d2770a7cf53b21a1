# `kneecosim topics | echo | hz | record`: their command line (watch/inspect.h does the work).
add_library(kneecosim_inspect_commands inspect_commands.cpp)
kneecosim_plumbing_sources(inspect_commands.cpp)
target_include_directories(kneecosim_inspect_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_inspect_commands PUBLIC CLI11::CLI11 PRIVATE kneecosim_watch)

add_executable(kneecosim main.cpp analytic_figures.cpp animate_command.cpp scenarios_command.cpp)
kneecosim_plumbing_sources(main.cpp animate_command.cpp scenarios_command.cpp dashboard_command.cpp)
target_compile_definitions(kneecosim PRIVATE KNEECOSIM_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
# `kneecosim dashboard`: cpp-httplib serves web/ (copied to ${PROJECT_BINARY_DIR}/web).
add_library(kneecosim_dashboard_command dashboard_command.cpp)
target_compile_definitions(kneecosim_dashboard_command PRIVATE KNEECOSIM_WEB_DIR="${PROJECT_BINARY_DIR}/web")
target_include_directories(kneecosim_dashboard_command PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_dashboard_command
  PUBLIC CLI11::CLI11
  PRIVATE kneecosim_watch kneecosim_process PkgConfig::HTTPLIB nlohmann_json::nlohmann_json fmt::fmt)
add_dependencies(kneecosim_dashboard_command kneecosim_web)
target_link_libraries(kneecosim PRIVATE kneecosim_orchestrator_core kneecosim_process kneecosim_security_command kneecosim_inspect_commands kneecosim_dashboard_command CLI11::CLI11 fmt::fmt)
# --transport dds: the launcher, and the four executables it starts from this folder.
target_link_libraries(kneecosim PRIVATE kneecosim_dds_run)
add_dependencies(kneecosim
  kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank kneecosim-plot)
