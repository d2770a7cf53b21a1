add_library(kneecosim_left_leg left_leg.cpp)
target_link_libraries(kneecosim_left_leg PUBLIC kneecosim_runtime)

# The participant process. Built next to the kneecosim binary, where `kneecosim run` looks.
add_executable(kneecosim-left-leg main.cpp)
target_link_libraries(kneecosim-left-leg PRIVATE kneecosim_left_leg kneecosim_participant_main)
set_target_properties(kneecosim-left-leg PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
