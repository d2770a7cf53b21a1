add_executable(kneecosim main.cpp analytic_figures.cpp)
target_link_libraries(kneecosim PRIVATE kneecosim_orchestrator_core CLI11::CLI11 fmt::fmt)
