find_package(benchmark CONFIG REQUIRED)

# Runtime kernels against each other and against the machine's limits (roofline table).
add_executable(pneuma_bench bench_runtime.cpp roofline.cpp)
target_link_libraries(pneuma_bench PRIVATE pneuma::runtime pneuma::baker_core benchmark::benchmark)
# The machine-limit probes need AVX2+FMA code; they run only where the CPU has it.
set_source_files_properties(roofline.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")

# Breath clips: sampling per NPC per frame and the per-NPC update (clip, procedural, crossfade).
add_executable(pneuma_bench_clip bench_clip.cpp)
target_link_libraries(pneuma_bench_clip PRIVATE pneuma::runtime pneuma::baker_core benchmark::benchmark)
