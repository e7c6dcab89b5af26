# libFuzzer harnesses, one per input path. Build with clang (scripts/fuzz.sh does); the top-level
# CMakeLists instruments every library for coverage and ASan + UBSan when PNEUMA_BUILD_FUZZ is on.
function(pneuma_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()
pneuma_fuzzer(fuzz_pnb pneuma::runtime)
pneuma_fuzzer(fuzz_pnc pneuma::runtime)
pneuma_fuzzer(fuzz_pnml pneuma::baker_core)
pneuma_fuzzer(fuzz_clip_csv pneuma::baker_core)
if(PNEUMA_BUILD_BAKER)  # the mesh, corpus and glTF readers live in pneuma::baker
  pneuma_fuzzer(fuzz_corpus pneuma::baker)
  pneuma_fuzzer(fuzz_ply pneuma::baker)
  pneuma_fuzzer(fuzz_obj pneuma::baker)
  pneuma_fuzzer(fuzz_gltf pneuma::baker)
endif()
