add_executable(kneecosim main.cpp analytic_figures.cpp animate_command.cpp)
target_link_libraries(kneecosim PRIVATE kneecosim_orchestrator_core kneecosim_security_command kneecosim_inspect_commands CLI11::CLI11 fmt::fmt)
# --transport dds: the launcher, and the four executables it starts from this folder.
target_link_libraries(kneecosim PRIVATE kneecosim_dds_run)
add_dependencies(kneecosim
  kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank kneecosim-plot)
