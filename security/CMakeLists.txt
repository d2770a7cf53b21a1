# DDS Security artifacts (issue 6): the access table, `kneecosim security init` (CA, identity
# certificates, signed governance and permissions) and the Fast DDS participant properties.
# No Fast DDS here: the DDS layer copies SecurityProperties() into its QoS.
add_library(kneecosim_security security.cpp pki.cpp)
target_include_directories(kneecosim_security PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_security
  PUBLIC kneecosim_model kneecosim_topics
  PRIVATE OpenSSL::Crypto fmt::fmt)

# The `kneecosim security` subcommand; app/kneecosim links it.
add_library(kneecosim_security_command ${PROJECT_SOURCE_DIR}/app/security_command.cpp)
kneecosim_plumbing_sources(${PROJECT_SOURCE_DIR}/app/security_command.cpp)
target_link_libraries(kneecosim_security_command
  PUBLIC kneecosim_security CLI11::CLI11
  PRIVATE fmt::fmt)
