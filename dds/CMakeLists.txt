# The DDS transport: the one folder that includes fastdds/ (and the generated IDL types, linked
# PRIVATE so they never leak past it). Public headers: dds_options.h, topics.h,
# participant_node.h, orchestrator_node.h, observer.h, discovery_server.h, shm_cleanup.h;
# bus.h is internal.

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

# The topic table (dds/topics.h): plain values, no Fast DDS; security/ builds its permissions
# from it.
add_library(kneecosim_topics INTERFACE)
target_include_directories(kneecosim_topics INTERFACE ${PROJECT_SOURCE_DIR})

add_library(kneecosim_dds
  dds_options.cpp bus.cpp participant_node.cpp orchestrator_node.cpp observer.cpp shm_cleanup.cpp
  discovery_server.cpp round_trace.cpp)
target_link_libraries(kneecosim_dds
  PUBLIC kneecosim_runtime kneecosim_topics
  PRIVATE kneecosim_idl kneecosim_config kneecosim_security fastrtps fastcdr fmt::fmt)
target_compile_definitions(kneecosim_dds PRIVATE KNEECOSIM_BUILD_ID="${KNEECOSIM_BUILD_ID}")
