cmake_minimum_required(VERSION 3.22)
project(kneecosim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Every dependency is found once, here; a missing one names the Debian package to install.
macro(kneecosim_require name package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "kneecosim needs ${name}: install it with `apt-get install -y ${package}` "
                        "(or run the README's set-up command).")
  endif()
endmacro()
kneecosim_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
kneecosim_require(SUNDIALS libsundials-dev COMPONENTS cvode arkode nvecserial sunnonlinsolfixedpoint)
kneecosim_require(fastcdr libfastcdr-dev)
kneecosim_require(fastrtps libfastrtps-dev 2.9)
kneecosim_require(tomlplusplus libtomlplusplus-dev)
kneecosim_require(CLI11 libcli11-dev)
kneecosim_require(nlohmann_json nlohmann-json3-dev)
kneecosim_require(fmt libfmt-dev)
kneecosim_require(OpenSSL libssl-dev)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)  # `kneecosim dashboard`
endif()
if(NOT HTTPLIB_FOUND)
  message(FATAL_ERROR "kneecosim needs cpp-httplib: `apt-get install -y libcpp-httplib-dev pkg-config`.")
endif()
find_program(FASTDDSGEN fastddsgen)
if(NOT FASTDDSGEN)
  message(FATAL_ERROR "kneecosim needs fastddsgen to generate the IDL types: "
                      "`apt-get install -y fastddsgen`.")
endif()
# A run's trajectory.png: PLplot's pngcairo driver (orchestrator/trajectory_plot_main.cpp).
if(PkgConfig_FOUND)
  pkg_check_modules(PLPLOT QUIET IMPORTED_TARGET plplot)
endif()
if(NOT PLPLOT_FOUND)
  message(FATAL_ERROR "kneecosim draws a run's plot with PLplot: "
                      "`apt-get install -y libplplot-dev plplot-driver-cairo`.")
endif()
find_program(KNEECOSIM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT KNEECOSIM_PYTHON)
  message(FATAL_ERROR "kneecosim plots with Debian's python3 and matplotlib: "
                      "`apt-get install -y python3-matplotlib`.")
endif()

option(KNEECOSIM_BUILD_TESTS "Build the test suite" ON)

add_compile_options(-Wall -Wextra)

# Command-line plumbing (parsing options, JSON, printing, serving the dashboard's page) is
# compiled at -O1 in Release builds: these files are heavy on header-only libraries (CLI11,
# nlohmann-json, cpp-httplib), and -O1 takes a third less compile time than -O3 (app/main.cpp:
# 12.6 against 19.1 s of CPU). Nothing that is computed changes: the numerics are in model/,
# runtime/ and the role folders, compiled as before.
function(kneecosim_plumbing_sources)
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                                PROPERTIES COMPILE_OPTIONS -O1)
  endif()
endfunction()

add_subdirectory(model)
add_subdirectory(runtime)
add_subdirectory(config)
add_subdirectory(left_leg)
add_subdirectory(right_leg)
add_subdirectory(crank)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(process)
add_subdirectory(watch)
add_subdirectory(security)
add_subdirectory(orchestrator)
add_subdirectory(web)
add_subdirectory(app)

if(KNEECOSIM_BUILD_TESTS)
  add_subdirectory(bench)  # built with the tests: the main job needs no benchmark
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
