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
  adjust_command.cc
)
set_target_properties(eocal_app PROPERTIES OUTPUT_NAME eocal)
target_link_libraries(eocal_app PRIVATE eocal::eocal gflags glog::glog)
# Opt-in: the command's own global operator new and delete, which give blocks of 1 MiB or more
# their own 2 MiB-aligned huge-page mapping (lib/src/base/huge_page_new.h; docs/performance.md).
# By default the command uses the C library's allocator, as any program.
option(EOCAL_HUGE_PAGE_NEW "Give the eocal command the huge-page global operator new" OFF)
if(EOCAL_HUGE_PAGE_NEW)
  target_link_libraries(eocal_app PRIVATE eocal_huge_page_new)
endif()
if(BUILD_SHARED_LIBS)
  set_target_properties(eocal_app PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()
# Opt-in: the command's dependencies linked statically where the system has their archives, at a
# fixed address (not position independent: no ASLR for its code; cmake/static_deps_link.sh, which
# falls back to the ordinary link). It saves process start-up time (docs/performance.md) and gives
# up the standard hardened link, so it is off by default.
option(EOCAL_STATIC_CLI_DEPS "Link the eocal command statically at a fixed address (not PIE)" OFF)
if(EOCAL_STATIC_CLI_DEPS AND CMAKE_SYSTEM_NAME STREQUAL "Linux" AND NOT BUILD_SHARED_LIBS
   AND NOT EOCAL_SANITIZE AND NOT EOCAL_FUZZ)
  set_property(TARGET eocal_app PROPERTY RULE_LAUNCH_LINK
               "${PROJECT_SOURCE_DIR}/cmake/static_deps_link.sh")
endif()
install(TARGETS eocal_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
