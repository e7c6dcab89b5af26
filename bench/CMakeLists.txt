find_package(benchmark CONFIG REQUIRED)

# Runtime kernels against each other and against the machine's limits (roofline table).
add_executable(pneuma_bench bench_runtime.cpp roofline.cpp roofline_avx512.cpp)
target_link_libraries(pneuma_bench PRIVATE pneuma::runtime pneuma::baker_core benchmark::benchmark)
# BreathSCAPE's per-frame Poisson solve against the runtime on the same bake (bench_scape.cpp).
# It needs the whole baker (the learned model, the bake, the solver), linked into this same
# binary so that the ratio comes from one run, like the kernels' own ratios; the runtime library
# itself still depends on nothing.
# The runtime on real bakes, compressed and not (bench_characters.cpp), in the same binary too.
if(PNEUMA_BUILD_BAKER)
  target_sources(pneuma_bench PRIVATE bench_scape.cpp bench_characters.cpp)
  target_link_libraries(pneuma_bench PRIVATE pneuma::baker)
  target_compile_definitions(pneuma_bench PRIVATE PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  target_include_directories(pneuma_bench PRIVATE ${PROJECT_SOURCE_DIR}/baker/tool)  # share_path.hpp
endif()
# The machine-limit probes need AVX2+FMA code; they run only where the CPU has it.
set_source_files_properties(roofline.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(roofline_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f")

# pneuma_bench_vulkan: the GPU evaluator (lavapipe here; scripts/gpu-bench.sh on a real GPU).
if(PNEUMA_BUILD_VULKAN)
  add_executable(pneuma_bench_vulkan bench_vulkan.cpp)
  target_link_libraries(pneuma_bench_vulkan PRIVATE pneuma::vulkan pneuma_vulkan_volk pneuma::baker_core benchmark::benchmark_main)
  target_compile_options(pneuma_bench_vulkan PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
endif()
# Breath clips: sampling per NPC per frame and the per-NPC update (clip, procedural, crossfade).
add_executable(pneuma_bench_clip bench_clip.cpp)
target_link_libraries(pneuma_bench_clip PRIVATE pneuma::runtime pneuma::baker_core benchmark::benchmark)

# Bake speed (a 50,000-vertex character, target < 60 s): a timed program, not Google Benchmark.
if(PNEUMA_BUILD_BAKER)
  add_executable(pneuma_bench_bake bench_bake.cpp)
  target_link_libraries(pneuma_bench_bake PRIVATE pneuma::baker)
endif()
