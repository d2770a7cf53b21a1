# The wire types: fastddsgen turns kneecosim.idl into C++ in the build tree (nothing generated is
# committed). `-replace` because without it fastddsgen skips existing files and still exits 0.
# Only dds/ links this target: the generated types never leak past it.
set(KNEECOSIM_IDL ${CMAKE_CURRENT_SOURCE_DIR}/kneecosim.idl)
set(KNEECOSIM_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
set(KNEECOSIM_IDL_SOURCES
  ${KNEECOSIM_IDL_OUT}/kneecosim.cxx ${KNEECOSIM_IDL_OUT}/kneecosim.h
  ${KNEECOSIM_IDL_OUT}/kneecosimPubSubTypes.cxx ${KNEECOSIM_IDL_OUT}/kneecosimPubSubTypes.h)
add_custom_command(
  OUTPUT ${KNEECOSIM_IDL_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${KNEECOSIM_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -d ${KNEECOSIM_IDL_OUT} ${KNEECOSIM_IDL}
  DEPENDS ${KNEECOSIM_IDL}
  COMMENT "fastddsgen kneecosim.idl"
  VERBATIM)
add_library(kneecosim_idl STATIC ${KNEECOSIM_IDL_SOURCES})
target_include_directories(kneecosim_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(kneecosim_idl PUBLIC fastrtps fastcdr)
# Generated code is not ours to warn about.
target_compile_options(kneecosim_idl PRIVATE -w)
set_target_properties(kneecosim_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
