configure_file(include/eocal/version.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/eocal/version.h"
  @ONLY)

add_library(eocal
  # The concept folders, lowest first (docs/architecture.md): a folder includes only itself and
  # the folders before it (tests/layering_test.py).
  src/base/error.cc
  src/base/id_list.cc
  src/base/statistics.cc
  src/base/unique_ids.cc
  src/model/angles.cc
  src/model/axis_terms.cc
  src/model/calibration.cc
  src/model/first_order_terms.cc
  src/model/geodetic.cc
  src/model/localization.cc
  src/model/observations.cc
  src/model/parameters.cc
  src/model/residuals.cc
  src/model/rotation.cc
  src/model/simulate.cc
  src/model/types.cc
  src/estimation/closed_form.cc
  src/estimation/covariance.cc
  src/estimation/design.cc
  src/estimation/identifiability.cc
  src/estimation/initial_guess.cc
  src/estimation/outlier_refit.cc
  src/estimation/paper_flow.cc
  src/estimation/pointing_array.cc
  src/estimation/pointing_cost.cc
  src/estimation/problem_builder.cc
  src/estimation/refine.cc
  src/estimation/refine_summary.cc
  src/estimation/reliability.cc
  src/estimation/robust_scale.cc
  src/estimation/solver_state.cc
  src/analysis/cross_validation.cc
  src/analysis/term_selection.cc
  src/calibrate/calibrate.cc
  src/calibrate/calibrate_options.cc
  src/calibrate/calibration_record.cc
  src/calibrate/compare.cc
  src/calibrate/verdict.cc
  src/io/calibration_json.cc
  src/io/csv_lexer.cc
  src/io/csv_reader.cc
  src/io/csv_table.cc
  src/io/csv_writer.cc
  src/io/file_text.cc
  src/io/observation_columns.cc
  src/io/output_files.cc
  src/io/read_observations.cc
  src/io/tpoint.cc
  src/report/report.cc
  src/report/svg_plot.cc
  src/apply/apply.cc
  src/network/network.cc
  src/network/network_csv.cc
  src/network/network_intersect.cc
  src/network/network_layout.cc
  src/network/network_outliers.cc
  src/network/network_record.cc
  src/network/network_report.cc
  src/network/network_schur.cc
  src/network/network_simulate.cc
  src/network/network_solve.cc
  src/network/shared_targets.cc
  src/plan/plan.cc
  src/plan/plan_report.cc
  src/batch/batch.cc
  src/batch/batch_manifest.cc
  src/batch/batch_output.cc
  src/batch/drift_report.cc
)
add_library(eocal::eocal ALIAS eocal)
target_include_directories(eocal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The internal headers, by folder: #include "estimation/solver_state.h".
target_include_directories(eocal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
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

# The eocal command's allocation policy (src/base/huge_page_new.h): global operator new and delete
# that give large blocks huge pages. Linked into executables that want it, not into the library.
add_library(eocal_huge_page_new OBJECT src/base/huge_page_new.cc)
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
