add_library(kneecosim_right_leg right_leg.cpp)
target_link_libraries(kneecosim_right_leg PUBLIC kneecosim_runtime)

# The participant process. Built next to the kneecosim binary, where `kneecosim run` looks.
add_executable(kneecosim-right-leg main.cpp)
target_link_libraries(kneecosim-right-leg PRIVATE kneecosim_right_leg kneecosim_participant_main)
set_target_properties(kneecosim-right-leg PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
