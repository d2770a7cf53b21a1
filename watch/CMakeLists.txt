# Watching runs from the outside, on the passive observer of dds/observer.h: `kneecosim topics |
# echo | hz | record` (inspect.h) and the dashboard's data source (dashboard_observer.h).
add_library(kneecosim_watch inspect.cpp dashboard_observer.cpp)
kneecosim_plumbing_sources(inspect.cpp dashboard_observer.cpp)
target_link_libraries(kneecosim_watch
  PUBLIC kneecosim_dds
  PRIVATE kneecosim_process fmt::fmt nlohmann_json::nlohmann_json)
