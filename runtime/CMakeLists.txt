add_library(kneecosim_runtime
  messages.cpp participant.cpp participant_runner.cpp scenario.cpp trajectory.cpp waveform.cpp
  window_driver.cpp window_solver.cpp lockstep.cpp orchestrator_loop.cpp inprocess_bus.cpp roster.cpp monolithic.cpp)
target_link_libraries(kneecosim_runtime PUBLIC kneecosim_model PRIVATE fmt::fmt)
