# The DDS bus: the one folder that includes fastdds/ (and the generated IDL types, linked
# PRIVATE so they never leak past it). Public headers: dds_options.h, participant_node.h,
# participant_main.h, orchestrator_node.h, signal_watcher.h; bus.h is internal.

# The build id the processes of one run must share: version, git commit, IDL hash.
file(SHA256 ${PROJECT_SOURCE_DIR}/idl/kneecosim.idl KNEECOSIM_IDL_SHA256)
string(SUBSTRING ${KNEECOSIM_IDL_SHA256} 0 12 KNEECOSIM_IDL_SHORT)
execute_process(
  COMMAND git -C ${PROJECT_SOURCE_DIR} rev-parse --short=12 HEAD
  OUTPUT_VARIABLE KNEECOSIM_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET RESULT_VARIABLE KNEECOSIM_GIT_RESULT)
if(NOT KNEECOSIM_GIT_RESULT EQUAL 0 OR KNEECOSIM_GIT_COMMIT STREQUAL "")
  set(KNEECOSIM_GIT_COMMIT "nogit")
endif()
set(KNEECOSIM_BUILD_ID "${PROJECT_VERSION}+${KNEECOSIM_GIT_COMMIT}.idl-${KNEECOSIM_IDL_SHORT}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/kneecosim.idl)

add_library(kneecosim_dds
  dds_options.cpp bus.cpp participant_node.cpp participant_main.cpp orchestrator_node.cpp
  signal_watcher.cpp shm_cleanup.cpp discovery_server.cpp)
target_link_libraries(kneecosim_dds
  PUBLIC kneecosim_runtime
  PRIVATE kneecosim_idl kneecosim_config kneecosim_security fastrtps fastcdr CLI11::CLI11 fmt::fmt)
target_compile_definitions(kneecosim_dds PRIVATE KNEECOSIM_BUILD_ID="${KNEECOSIM_BUILD_ID}")
kneecosim_plumbing_sources(participant_main.cpp inspect.cpp dashboard_observer.cpp
                           ${PROJECT_SOURCE_DIR}/app/inspect_commands.cpp)

# Watching a run from the outside: `kneecosim topics | echo | hz | record` (dds/inspect.h,
# README.md, "Watching a run"), and their command-line face (app/inspect_commands.h).
add_library(kneecosim_inspect inspect.cpp)
target_link_libraries(kneecosim_inspect
  PUBLIC kneecosim_runtime
  PRIVATE kneecosim_dds kneecosim_idl fastrtps fastcdr fmt::fmt)
add_library(kneecosim_inspect_commands ${PROJECT_SOURCE_DIR}/app/inspect_commands.cpp)
target_include_directories(kneecosim_inspect_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_inspect_commands
  PUBLIC CLI11::CLI11
  PRIVATE kneecosim_inspect kneecosim_dds)

# The live dashboard's data source (dds/dashboard_observer.h): plain structs, no Fast DDS types.
add_library(kneecosim_dashboard_observer dashboard_observer.cpp)
target_link_libraries(kneecosim_dashboard_observer
  PUBLIC kneecosim_runtime
  PRIVATE kneecosim_dds kneecosim_idl fastrtps fastcdr fmt::fmt nlohmann_json::nlohmann_json)
