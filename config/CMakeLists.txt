add_library(kneecosim_config scenario_loader.cpp)
kneecosim_plumbing_sources(scenario_loader.cpp)
target_link_libraries(kneecosim_config
  PUBLIC kneecosim_runtime
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt OpenSSL::Crypto)
