# Benchmarks, run by hand (never by the test suite): see docs/performance.md.
find_package(benchmark REQUIRED)
add_executable(compositing_benchmark compositing_benchmark.cpp)
target_link_libraries(compositing_benchmark PRIVATE sortlast_composite benchmark::benchmark sortlast_warnings)
target_include_directories(compositing_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
