configure_file(include/eocal/version.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/eocal/version.h"
  @ONLY)

add_library(eocal
  src/types.cc
  src/parameters.cc
  src/angles.cc
  src/rotation.cc
  src/calibration.cc
  src/axis_terms.cc
  src/error.cc
  src/id_list.cc
  src/observations.cc
  src/closed_form.cc
  src/paper_flow.cc
  src/residuals.cc
  src/geodetic.cc
  src/simulate.cc
  # The refinement (refine.cc is the pipeline; pointing_cost.cc the one autodiff unit).
  src/solver_state.cc
  src/pointing_array.cc
  src/pointing_cost.cc
  src/robust_scale.cc
  src/initial_guess.cc
  src/problem_builder.cc
  src/outlier_refit.cc
  src/identifiability.cc
  src/covariance.cc
  src/reliability.cc
  src/refine_summary.cc
  src/refine.cc
  src/design.cc
  src/cross_validation.cc
  src/term_selection.cc
  src/plan.cc
  src/plan_report.cc
  src/statistics.cc
  # Input/output.
  src/csv_reader.cc
  src/unique_ids.cc
  src/read_observations.cc
  src/observation_columns.cc
  src/csv_lexer.cc
  src/csv_table.cc
  src/tpoint.cc
  src/output_files.cc
  src/calibration_record.cc
  src/calibration_json.cc
  src/calibrate.cc
  src/localization.cc
  src/apply.cc
  src/report.cc
  src/svg_plot.cc
  src/compare.cc
  src/csv_writer.cc
  src/batch_manifest.cc
  src/batch.cc
  src/batch_output.cc
  src/drift_report.cc
)
add_library(eocal::eocal ALIAS eocal)
target_include_directories(eocal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(eocal PUBLIC cxx_std_17)
# nlohmann_json is header-only and used only in calibration_json.cc: a consumer of the installed
# package needs no JSON headers (BUILD_INTERFACE keeps it out of the exported link interface).
target_link_libraries(eocal
  PUBLIC Eigen3::Eigen
  PRIVATE Ceres::ceres GeographicLib::GeographicLib
          $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
set_target_properties(eocal PROPERTIES POSITION_INDEPENDENT_CODE ON VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# A shared libeocal exports the public API only (eocal.map): not eocal::internal, nor the
# libraries it is built on.
if(BUILD_SHARED_LIBS)
  target_link_options(eocal PRIVATE "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/eocal.map")
  set_target_properties(eocal PROPERTIES LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/eocal.map")
endif()

# The eocal command's allocation policy (eocal/huge_page_new.h): global operator new and delete
# that give large blocks huge pages. Linked into executables that want it, not into the library.
add_library(eocal_huge_page_new OBJECT src/huge_page_new.cc)
target_include_directories(eocal_huge_page_new PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_compile_features(eocal_huge_page_new PUBLIC cxx_std_17)

install(TARGETS eocal EXPORT eocalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/eocal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN "*.in" EXCLUDE)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/eocal/version.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/eocal)
