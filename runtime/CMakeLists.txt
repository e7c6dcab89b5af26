# pneuma::runtime: the engine-facing library. Links only the C++ standard library; built
# without exceptions and RTTI so engines that disable both can link it.
add_library(pneuma_runtime STATIC
  container.cpp baked.cpp weights.cpp evaluate.cpp cpu.cpp kernels_scalar.cpp
  clip.cpp breath.cpp)
add_library(pneuma::runtime ALIAS pneuma_runtime)
set_target_properties(pneuma_runtime PROPERTIES OUTPUT_NAME pneuma EXPORT_NAME runtime)
target_include_directories(pneuma_runtime PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(pneuma_runtime PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra)
# The scalar reference must stay one lane wide: no auto-vectorization, no contraction into FMA.
set_source_files_properties(kernels_scalar.cpp PROPERTIES COMPILE_OPTIONS "-fno-tree-vectorize;-ffp-contract=off")

if(NOT PNEUMA_NO_SIMD)
  if(EMSCRIPTEN)  # WebAssembly (runtime/wasm): SIMD128 chosen at build time, see kernels_wasm_simd128.cpp
    if(PNEUMA_WASM_SIMD128)
      target_sources(pneuma_runtime PRIVATE kernels_wasm_simd128.cpp)
      set_source_files_properties(kernels_wasm_simd128.cpp PROPERTIES COMPILE_OPTIONS "-msimd128")
      target_compile_definitions(pneuma_runtime PRIVATE PNEUMA_HAVE_WASM_SIMD128)
    endif()
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
    target_sources(pneuma_runtime PRIVATE kernels_sse2.cpp kernels_avx2.cpp kernels_avx512.cpp)
    set_source_files_properties(kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
    # Only this file may contain AVX-512 code; it runs after run-time detection (cpu.cpp).
    set_source_files_properties(kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mfma")
    target_compile_definitions(pneuma_runtime PRIVATE PNEUMA_HAVE_SSE2 PNEUMA_HAVE_AVX2 PNEUMA_HAVE_AVX512)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
    target_sources(pneuma_runtime PRIVATE kernels_neon.cpp)
    target_compile_definitions(pneuma_runtime PRIVATE PNEUMA_HAVE_NEON)
  endif()
endif()

install(TARGETS pneuma_runtime EXPORT pneumaTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
