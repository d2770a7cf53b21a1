# What the executables' processes share: the stop signals (one mechanism for every executable),
# the participant executables' main and command line, the DDS command-line options.
add_library(kneecosim_process signals.cpp)
target_include_directories(kneecosim_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_process PUBLIC kneecosim_model PRIVATE fmt::fmt)

# The main of kneecosim-left-leg, kneecosim-right-leg and kneecosim-crank.
add_library(kneecosim_participant_main participant_main.cpp)
kneecosim_plumbing_sources(participant_main.cpp)
target_link_libraries(kneecosim_participant_main
  PUBLIC kneecosim_dds
  PRIVATE kneecosim_process kneecosim_config CLI11::CLI11 fmt::fmt)
