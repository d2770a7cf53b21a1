add_library(kneecosim_crank crank_participant.cpp)
target_link_libraries(kneecosim_crank PUBLIC kneecosim_runtime)

# The participant process. Built next to the kneecosim binary, where `kneecosim run` looks.
add_executable(kneecosim-crank main.cpp)
target_link_libraries(kneecosim-crank PRIVATE kneecosim_crank kneecosim_participant_main)
set_target_properties(kneecosim-crank PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
