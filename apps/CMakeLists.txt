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
target_link_libraries(eocal_app PRIVATE eocal::eocal eocal_huge_page_new gflags glog::glog)
if(BUILD_SHARED_LIBS)
  set_target_properties(eocal_app PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()
# The command's dependencies linked statically where the system has their archives (Linux; not
# with the shared library or the sanitizers): a process then starts in about 2 ms of CPU instead
# of about 10 (cmake/static_deps_link.sh; it falls back to the ordinary link).
option(EOCAL_STATIC_CLI_DEPS "Link the eocal command's system libraries statically when possible" ON)
if(EOCAL_STATIC_CLI_DEPS AND CMAKE_SYSTEM_NAME STREQUAL "Linux" AND NOT BUILD_SHARED_LIBS
   AND NOT EOCAL_SANITIZE AND NOT EOCAL_FUZZ)
  set_property(TARGET eocal_app PROPERTY RULE_LAUNCH_LINK
               "${PROJECT_SOURCE_DIR}/cmake/static_deps_link.sh")
endif()
install(TARGETS eocal_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
