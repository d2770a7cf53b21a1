# kneecosim-bench-lockstep (bench/dds_limit/lockstep.cpp): the wire's limit for a per-step
# scheme, plain Fast DDS, run by bench/round.py. Its IDL is generated into the build tree as the
# product's is (idl/CMakeLists.txt).
set(BENCH_IDL ${CMAKE_CURRENT_SOURCE_DIR}/dds_limit/lockstep.idl)
set(BENCH_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(BENCH_IDL_SOURCES
  ${BENCH_IDL_OUT}/lockstep.cxx ${BENCH_IDL_OUT}/lockstep.h
  ${BENCH_IDL_OUT}/lockstepPubSubTypes.cxx ${BENCH_IDL_OUT}/lockstepPubSubTypes.h)
add_custom_command(
  OUTPUT ${BENCH_IDL_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${BENCH_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -d ${BENCH_IDL_OUT} ${BENCH_IDL}
  DEPENDS ${BENCH_IDL}
  COMMENT "fastddsgen lockstep.idl"
  VERBATIM)
add_library(kneecosim_bench_idl STATIC ${BENCH_IDL_SOURCES})
target_include_directories(kneecosim_bench_idl PUBLIC ${BENCH_IDL_OUT})
target_link_libraries(kneecosim_bench_idl PUBLIC fastrtps fastcdr)
target_compile_options(kneecosim_bench_idl PRIVATE -w)

add_executable(kneecosim-bench-lockstep dds_limit/lockstep.cpp)
target_link_libraries(kneecosim-bench-lockstep PRIVATE kneecosim_bench_idl)
set_target_properties(kneecosim-bench-lockstep PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/bench)
