find_package(benchmark REQUIRED)
add_executable(eocal_benchmarks closed_form_benchmark.cc)
target_link_libraries(eocal_benchmarks PRIVATE eocal::eocal benchmark::benchmark benchmark::benchmark_main)
