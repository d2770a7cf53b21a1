add_library(kneecosim_model torque_drive.cpp crank.cpp cvode_integrator.cpp one_step_integrator.cpp errors.cpp)
target_include_directories(kneecosim_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kneecosim_model
  PUBLIC SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial
  PRIVATE Eigen3::Eigen SUNDIALS::sunnonlinsolfixedpoint)
