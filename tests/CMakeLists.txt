find_package(GTest REQUIRED)
include(GoogleTest)

add_library(eocal_test_support STATIC test_support.cc)
target_link_libraries(eocal_test_support PUBLIC eocal::eocal GTest::gtest)
target_compile_definitions(eocal_test_support PUBLIC
  EOCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  EOCAL_BINARY="$<TARGET_FILE:eocal_app>"
  EOCAL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

set(EOCAL_TEST_SOURCES
  angles_test.cc
  rotation_test.cc
  calibration_test.cc
  closed_form_test.cc
  csv_lexer_test.cc
  paper_flow_test.cc
  csv_reader_test.cc
  calibration_json_test.cc
  geodetic_test.cc
  cli_test.cc
  refine_test.cc
  pointing_residual_test.cc
  apply_test.cc
  report_test.cc
  tpoint_test.cc
  solver_state_test.cc
  pointing_cost_test.cc
  identifiability_test.cc
  problem_builder_test.cc
  pointing_array_test.cc
  initial_guess_test.cc
  outlier_refit_test.cc
  covariance_test.cc
  refine_summary_test.cc
  parameters_test.cc
  first_order_terms_test.cc
  types_test.cc
  robust_scale_test.cc
  calibrate_test.cc
  compare_test.cc
  csv_writer_test.cc
  design_test.cc
  residuals_test.cc
  simulate_test.cc
  invariance_test.cc
  bad_inputs_test.cc
  statistics_test.cc
  batch_test.cc
  cross_validation_test.cc
  term_selection_test.cc
  plan_test.cc
  id_list_test.cc
  unique_ids_test.cc
  parallel_test.cc
  observations_test.cc
  reference_sigma_test.cc
  network_test.cc
  shared_targets_test.cc
  network_outliers_test.cc
  network_terms_test.cc
  network_report_test.cc
  output_files_test.cc
)
add_executable(eocal_tests ${EOCAL_TEST_SOURCES})
target_link_libraries(eocal_tests PRIVATE eocal_test_support GTest::gtest_main Ceres::ceres
  nlohmann_json::nlohmann_json)
# Unit tests of the internal pieces (the refinement's phases) include lib/src headers.
target_include_directories(eocal_tests PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
add_dependencies(eocal_tests eocal_app)
gtest_discover_tests(eocal_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The opt-in allocation policy of the command (EOCAL_HUGE_PAGE_NEW, src/base/huge_page_new.h) in a
# test binary of its own: it replaces the global operator new of the whole process.
add_executable(huge_page_new_tests huge_page_new_test.cc)
target_link_libraries(huge_page_new_tests PRIVATE eocal::eocal GTest::gtest_main
  eocal_huge_page_new)
target_include_directories(huge_page_new_tests PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
gtest_discover_tests(huge_page_new_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The hardening of the built command and Python module (PIE, GNU_RELRO, BIND_NOW), from their ELF
# headers.
if(EOCAL_HARDENING AND NOT BUILD_SHARED_LIBS)
  add_test(NAME hardening COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-hardening
    $<TARGET_FILE:eocal_app> $<$<TARGET_EXISTS:eocal_python>:$<TARGET_FILE:eocal_python>>)
endif()

# An outside project links the installed package with find_package(eocal). (Not in the
# sanitizer build: the consumer would need the sanitizer runtime too.)
if(NOT EOCAL_SANITIZE)
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DVERSION=${PROJECT_VERSION}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DDATA_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600)
endif()

# The layering of lib/src (docs/architecture.md): no include from a lower folder to a higher one.
find_program(EOCAL_PYTHON3 python3)
if(EOCAL_PYTHON3)
  add_test(NAME layering COMMAND ${EOCAL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py
    ${PROJECT_SOURCE_DIR})
endif()

# Docs are code: every sh and python block of README.md and docs/*.md runs as written
# (tests/docs_test.py), with Debian's interpreter (the python blocks need numpy).
if(EOCAL_PYTHON_MODULE)
  add_test(NAME docs COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.py
    ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(docs PROPERTIES TIMEOUT 1800)
endif()

# The fuzz targets' corpora (and past crashes) replayed through their entry points.
foreach(target csv json apply tpoint manifest)
  add_executable(${target}_fuzz_replay ${PROJECT_SOURCE_DIR}/fuzz/${target}_fuzzer.cc ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cc)
  target_link_libraries(${target}_fuzz_replay PRIVATE eocal::eocal)
  add_test(NAME fuzz_replay_${target} COMMAND ${target}_fuzz_replay ${PROJECT_SOURCE_DIR}/fuzz/corpus/${target})
endforeach()

# The Python module's pytest suite (tests/python), with Debian's interpreter and pytest.
if(EOCAL_PYTHON_MODULE)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy"
    RESULT_VARIABLE EOCAL_HAVE_PYTEST OUTPUT_QUIET ERROR_QUIET)
  if(EOCAL_HAVE_PYTEST EQUAL 0)
    add_test(NAME python_pytest
      COMMAND ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_pytest PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;EOCAL_TEST_DATA_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data;EOCAL_BINARY=$<TARGET_FILE:eocal_app>")
  else()
    message(STATUS "eocal: the Python tests need python3-pytest and python3-numpy")
  endif()
endif()
