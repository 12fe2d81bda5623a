add_library(eocal
  src/angles.cc
  src/rotation.cc
  src/calibration.cc
  src/axis_terms.cc
  src/error.cc
  src/observations.cc
  src/closed_form.cc
  src/paper_flow.cc
  src/refine.cc
  src/residuals.cc
  src/geodetic.cc
  src/simulate.cc
  src/csv_reader.cc
  src/csv_lexer.cc
  src/tpoint.cc
  src/atomic_file.cc
  src/calibration_json.cc
  src/calibrate.cc
  src/apply.cc
  src/report.cc
  src/design.cc
  src/svg_plot.cc
  src/compare.cc
  src/csv_writer.cc
)
add_library(eocal::eocal ALIAS eocal)
target_include_directories(eocal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(eocal PUBLIC cxx_std_17)
target_link_libraries(eocal
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Ceres::ceres GeographicLib::GeographicLib)
set_target_properties(eocal PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(TARGETS eocal EXPORT eocalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/eocal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
