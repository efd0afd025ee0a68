find_package(benchmark REQUIRED)

add_executable(lucent_bench_foundation bench_foundation.cpp)
target_link_libraries(lucent_bench_foundation PRIVATE lucent_io lucent_render benchmark::benchmark
  lucent_warnings lucent_sanitizers)

add_executable(lucent_bench_tables bench_tables.cpp)
target_link_libraries(lucent_bench_tables PRIVATE lucent_analysis lucent_experiment benchmark::benchmark
  lucent_warnings lucent_sanitizers)
target_compile_definitions(lucent_bench_tables PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
