add_executable(eocal_app
  eocal_main.cc
  cli.cc
  commands.cc
  common_flags.cc
  calibrate_command.cc
  compare_command.cc
  simulate_command.cc
  apply_command.cc
  batch_command.cc
  plan_command.cc
)
set_target_properties(eocal_app PROPERTIES OUTPUT_NAME eocal)
target_link_libraries(eocal_app PRIVATE eocal::eocal gflags glog::glog)
if(BUILD_SHARED_LIBS)
  set_target_properties(eocal_app PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()
install(TARGETS eocal_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
