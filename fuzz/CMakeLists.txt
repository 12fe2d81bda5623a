# libFuzzer targets (clang only): the observations CSV reader, the calibration JSON reader, the
# apply input reader, the TPOINT readers and the batch manifest. Built and run by scripts/fuzz.
foreach(target csv_fuzzer json_fuzzer apply_fuzzer tpoint_fuzzer manifest_fuzzer)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE eocal::eocal)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
