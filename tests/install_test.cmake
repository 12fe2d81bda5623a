# Installs the built tree into a scratch prefix, configures and builds tests/consumer against it
# with find_package(eocal), and runs the consumer on the paper example.
file(REMOVE_RECURSE "${WORK_DIR}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BINARY_DIR}" --prefix "${WORK_DIR}/prefix"
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
# The installed package carries no JSON dependency: no header includes it, no target names it.
file(GLOB_RECURSE installed "${WORK_DIR}/prefix/include/eocal/*" "${WORK_DIR}/prefix/lib*/cmake/eocal/*")
foreach(f ${installed})
  file(READ "${f}" text)
  if(text MATCHES "nlohmann")
    message(FATAL_ERROR "installed file ${f} refers to nlohmann_json")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -S "${CONSUMER_DIR}" -B "${WORK_DIR}/build"
                "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix" -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${WORK_DIR}/build" -j2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND "${WORK_DIR}/build/consumer" "${DATA_DIR}/paper_example.csv"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed (${rc}):\n${out}\n${err}")
endif()
if(NOT out MATCHES "pitch_offset_deg -0\\.3000.* version ${VERSION}")
  message(FATAL_ERROR "unexpected consumer output:\n${out}")
endif()
message(STATUS "consumer output: ${out}")
