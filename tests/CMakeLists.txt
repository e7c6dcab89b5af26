find_package(doctest CONFIG REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)  # header-only: the clip tests read .pnc metadata
include(doctest)

# Runtime and asset tests: the runtime plus the header-only-dependency asset writer
# (pneuma::baker_core), so this binary also cross-builds for AArch64 and runs under qemu.
add_executable(pneuma_tests
  main.cpp test_container.cpp test_baked.cpp test_simd.cpp test_alloc.cpp test_malformed.cpp test_golden.cpp
  test_clip_runtime.cpp test_clip_format.cpp test_breath.cpp test_clip_import.cpp test_clip_detect.cpp test_clip_conventions.cpp test_clip_gltf.cpp)
target_link_libraries(pneuma_tests PRIVATE pneuma::runtime pneuma::baker_core nlohmann_json::nlohmann_json doctest::doctest)
target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
if(PNEUMA_NO_SIMD)
  target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_NO_SIMD)
endif()
doctest_discover_tests(pneuma_tests TEST_PREFIX "runtime: ")

# Tool and baker tests. Every glTF / GLB they make pneuma-bake (or its library) write goes through
# the Khronos glTF Validator where it is written (gltf_validator.hpp: scripts/validate-gltf.sh,
# npm gltf-validator installed into build/npm on first use).
set(_gltf_validator PNEUMA_VALIDATE_GLTF="${PROJECT_SOURCE_DIR}/scripts/validate-gltf.sh" PNEUMA_NPM_DIR="${CMAKE_BINARY_DIR}/npm")
if(PNEUMA_BUILD_BAKER)
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_executable(pneuma_tool_tests main.cpp test_tool.cpp test_clip_tool.cpp test_clip_gltf_write.cpp test_bake.cpp test_studio.cpp
    test_gltf_animation.cpp test_poisson.cpp test_compress.cpp)
  target_link_libraries(pneuma_tool_tests PRIVATE pneuma::baker nlohmann_json::nlohmann_json doctest::doctest)
  # The character's walk and the breathing played in three.js (test_gltf_animation.cpp:
  # scripts/check-gltf-animation.sh, npm three installed into build/npm-three on first use).
  target_compile_definitions(pneuma_tool_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>" ${_gltf_validator}
    PNEUMA_CHECK_GLTF_ANIMATION="${PROJECT_SOURCE_DIR}/scripts/check-gltf-animation.sh"
    PNEUMA_NPM_THREE_DIR="${CMAKE_BINARY_DIR}/npm-three"
    PNEUMA_DEFAULT_MODEL="${CMAKE_BINARY_DIR}/share/pneuma/default_model.pnml")
  add_dependencies(pneuma_tool_tests pneuma-bake)
  doctest_discover_tests(pneuma_tool_tests TEST_PREFIX "tool: ")


  # Body template, shape space, breathing generator, corpus and renderer. One binary so the
  # (slow, ~10 s) procedural template is built once and shared by all its cases.
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_executable(pneuma_body_tests main.cpp test_body_template.cpp test_shape_breathing.cpp test_corpus.cpp test_e2e.cpp)
  target_link_libraries(pneuma_body_tests PRIVATE pneuma::baker nlohmann_json::nlohmann_json doctest::doctest)
  target_compile_definitions(pneuma_body_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>" ${_gltf_validator})
  add_dependencies(pneuma_body_tests pneuma-bake)
  # The template is cached on disk for the test processes (CTest runs each case in its own
  # process): a setup test builds it once, every relink of the test binary clears it.
  set(_template_cache ${CMAKE_CURRENT_BINARY_DIR}/body_template.cache)
  add_custom_command(TARGET pneuma_body_tests POST_BUILD COMMAND ${CMAKE_COMMAND} -E rm -f ${_template_cache})
  add_test(NAME "body: build the template cache" COMMAND pneuma_body_tests "-tc=default template is a closed*")
  set_tests_properties("body: build the template cache" PROPERTIES
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}" FIXTURES_SETUP body_template)
  doctest_discover_tests(pneuma_body_tests TEST_PREFIX "body: " PROPERTIES
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}" FIXTURES_REQUIRED body_template)
  # Learning (issue 4): its targets on synth's own corpus (test_learn_synth.cpp, which shares
  # the body tests' template cache), the model format, bins and limits on a small test-only
  # fixture corpus (corpus_fixture.*, test_learn.cpp), and the fixture as a command for
  # scripts/learn-scale.sh (paper-scale timing).
  find_package(Eigen3 3.4 CONFIG REQUIRED)
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_library(pneuma_corpus_fixture STATIC corpus_fixture.cpp)
  target_link_libraries(pneuma_corpus_fixture PUBLIC pneuma::baker Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
  add_executable(pneuma_learn_tests main.cpp test_learn.cpp test_learn_synth.cpp test_learn_tool.cpp test_model_compact.cpp)
  target_link_libraries(pneuma_learn_tests PRIVATE pneuma_corpus_fixture doctest::doctest)
  target_compile_definitions(pneuma_learn_tests PRIVATE PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>"
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_dependencies(pneuma_learn_tests pneuma-bake)
  doctest_discover_tests(pneuma_learn_tests TEST_PREFIX "learn: " PROPERTIES
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}" FIXTURES_REQUIRED body_template)
  # What the compact storage of a learned model changes on baked characters (default_model_check.sh).
  add_executable(pneuma_compare_bakes compare_bakes.cpp)
  target_link_libraries(pneuma_compare_bakes PRIVATE pneuma::baker)
  add_executable(pneuma_make_corpus make_corpus.cpp)
  target_link_libraries(pneuma_make_corpus PRIVATE pneuma_corpus_fixture)

  # Reader limits and fuzzer regressions (tests/fuzz), huge and absurd inputs, partly unreadable
  # corpora (--skip-bad), and the kill test (every command that writes files killed at random
  # points: old file or new one, never a partial one); docs/reliability.md. Small and fast.
  add_executable(pneuma_input_tests main.cpp test_input_limits.cpp test_reliability.cpp)
  target_link_libraries(pneuma_input_tests PRIVATE pneuma_corpus_fixture nlohmann_json::nlohmann_json doctest::doctest)
  target_compile_definitions(pneuma_input_tests PRIVATE PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>" ${_gltf_validator})
  add_dependencies(pneuma_input_tests pneuma-bake)
  # synth, render and demo under the kill test read the body tests' template cache.
  doctest_discover_tests(pneuma_input_tests TEST_PREFIX "input: " PROPERTIES
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}" FIXTURES_REQUIRED body_template)
endif()

# Every public header compiles on its own (C headers as C and as C++).
file(GLOB _c_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.h)
file(GLOB _cxx_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.hpp
  ${PROJECT_SOURCE_DIR}/include/pneuma/baker/*.hpp)
if(NOT PNEUMA_BUILD_VULKAN)  # pneuma/vulkan.h needs the Vulkan headers
  list(REMOVE_ITEM _c_headers pneuma/vulkan.h)
endif()
set(_hdr_sources)
foreach(h IN LISTS _c_headers _cxx_headers)
  string(MAKE_C_IDENTIFIER ${h} id)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.cpp "#include \"${h}\"\n#include \"${h}\"\n")
  list(APPEND _hdr_sources ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.cpp)
endforeach()
foreach(h IN LISTS _c_headers)
  string(MAKE_C_IDENTIFIER ${h} id)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.c "#include \"${h}\"\n")
  list(APPEND _hdr_sources ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.c)
endforeach()
add_library(pneuma_header_check OBJECT ${_hdr_sources})
target_link_libraries(pneuma_header_check PRIVATE pneuma::baker_core)
if(PNEUMA_BUILD_BAKER)
  target_link_libraries(pneuma_header_check PRIVATE pneuma::baker)
endif()
if(PNEUMA_BUILD_VULKAN)
  target_link_libraries(pneuma_header_check PRIVATE Vulkan::Headers)
endif()
set_target_properties(pneuma_header_check PROPERTIES C_STANDARD 99)
target_compile_options(pneuma_header_check PRIVATE -Wall -Wextra -Werror)

# The Vulkan evaluator's tests: their own executable (links pneuma::vulkan).
if(PNEUMA_BUILD_VULKAN)
  add_subdirectory(vulkan)
endif()

if(PNEUMA_BUILD_BAKER)
  # The demo's output, made once (a fixture) for the page checks below: build/tests/demo/.
  set(_demo_dir ${CMAKE_CURRENT_BINARY_DIR}/demo)
  # The breath studio (studio/, with PNEUMA_BUILD_WASM) on CesiumMan and its walk when the shared data is there.
  set(_studio_character ${PROJECT_SOURCE_DIR}/../shared/data/characters/CesiumMan.glb)
  set(_demo_args)
  if(EXISTS ${_studio_character})
    set(_demo_args --studio-character ${_studio_character})
  endif()
  add_test(NAME "demo: pneuma-bake demo writes the page (fixture for the demo checks)"
           COMMAND pneuma-bake demo --quiet --out ${_demo_dir} ${_demo_args})
  set_tests_properties("demo: pneuma-bake demo writes the page (fixture for the demo checks)" PROPERTIES
    TIMEOUT 600 FIXTURES_REQUIRED body_template FIXTURES_SETUP demo_output
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}")
  # The demo's GLBs in three.js (the page's 3D view): loaded, animated, morph weights change.
  add_test(NAME "demo: the demo GLBs pass the glTF Validator and play in three.js (morph weights move)"
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-demo.sh ${_demo_dir} ${CMAKE_BINARY_DIR}/npm-three)
  set_tests_properties("demo: the demo GLBs pass the glTF Validator and play in three.js (morph weights move)" PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED demo_output)
  # The report page in Debian's chromium (playwright-core): no page errors, the 3D view loads the
  # GLB and animates it, every image and plot is there; screenshot: build/tests/demo_page.png.
  add_test(NAME "demo: the report page in chromium (3D view plays, images and plots present, screenshot)"
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-browser.sh ${_demo_dir} ${CMAKE_BINARY_DIR}/npm-browser
                   ${CMAKE_CURRENT_BINARY_DIR}/demo_page.png)
  set_tests_properties("demo: the report page in chromium (3D view plays, images and plots present, screenshot)" PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED demo_output RESOURCE_LOCK npm_browser)
  # The breath studio the demo wrote, in chromium (tests/studio_browser_check.mjs): runtime deltas on
  # the right vertices (against the native preview), chest-share slider, keyframe edit -> .pnc export
  # played back natively, a recording through the page's importer, the walk, screenshots
  # build/tests/studio_page.png and studio_heatmap.png. Under CI=true a missing chromium or npm fails.
  if(PNEUMA_WASM_ENABLED)
    set(_studio_recording ${PROJECT_SOURCE_DIR}/../shared/data/respiration/bio_eventrelated_100hz.csv)
    if(NOT EXISTS ${_studio_recording})
      set(_studio_recording "")
    endif()
    add_test(NAME "studio: the breath studio in chromium (deltas vs native preview, sliders, keyframes -> .pnc round trip, recording, walk, screenshots)"
             COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-studio.sh ${_demo_dir} studio/index.html $<TARGET_FILE:pneuma-bake>
                     ${CMAKE_BINARY_DIR}/npm-browser ${CMAKE_CURRENT_BINARY_DIR} ${_studio_recording})
    set_tests_properties("studio: the breath studio in chromium (deltas vs native preview, sliders, keyframes -> .pnc round trip, recording, walk, screenshots)"
      PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED demo_output RESOURCE_LOCK npm_browser)
  endif()
endif()

# The default model committed in baker/data/ is reproducible: scripts/default-model.sh run again
# gives the same bytes (about 2 minutes on 2 idle cores, 3.3 GB: not in sanitizer builds). Then
# what its compact storage changes for the user: the float32 model the script learned and the
# committed compact one, baked onto the demo's default body (exact path) and CesiumMan (transfer
# path) and evaluated by the runtime off the table knots (10-25 s).
if(PNEUMA_BUILD_BAKER AND NOT PNEUMA_SANITIZE)
  set(_regen ${CMAKE_CURRENT_BINARY_DIR}/default_model_regen)
  add_test(NAME "default model: scripts/default-model.sh reproduces the committed default_model.pnml and its report, and demo learns the same"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/default_model_check.sh $<TARGET_FILE:pneuma-bake> ${PROJECT_SOURCE_DIR}/baker/data ${_regen}
                   ${CMAKE_BINARY_DIR}/npm)
  set_tests_properties("default model: scripts/default-model.sh reproduces the committed default_model.pnml and its report, and demo learns the same"
    PROPERTIES TIMEOUT 1500 FIXTURES_REQUIRED body_template FIXTURES_SETUP default_model_float
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}")
  set(_cesium ${PROJECT_SOURCE_DIR}/../shared/data/characters/CesiumMan.glb)
  if(NOT EXISTS ${_cesium})
    set(_cesium "")
  endif()
  add_test(NAME "default model: its compact storage moves baked vertices by under 0.01 mm and the volume by under 1e-4 L (default body, CesiumMan)"
           COMMAND pneuma_compare_bakes ${_regen}/float.pnml ${PROJECT_SOURCE_DIR}/baker/data/default_model.pnml --default-body ${_cesium}
                   --max-mm 0.01 --max-volume-l 1e-4)
  set_tests_properties("default model: its compact storage moves baked vertices by under 0.01 mm and the volume by under 1e-4 L (default body, CesiumMan)"
    PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED "body_template;default_model_float" ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}")
endif()

# Every pneuma-bake command shown in README.md and docs/*.md: options checked against the
# tool's own `COMMAND --help`, and run for real where the test can prepare the inputs in seconds
# (the GLBs they write through the glTF Validator); a second test runs the heavy ones (synth,
# render, learn, demo).
if(PNEUMA_BUILD_BAKER)
  find_package(Python3 COMPONENTS Interpreter)
  if(NOT Python3_Interpreter_FOUND AND "$ENV{CI}" STREQUAL "true")
    message(FATAL_ERROR "python3 not found: the docs tests would be left out (CI=true, where a skip is a failure)")
  endif()
  if(Python3_Interpreter_FOUND)
    add_test(NAME "docs: every pneuma-bake command in README.md and docs/*.md"
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py $<TARGET_FILE:pneuma-bake>
                     ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands)
    set_tests_properties("docs: every pneuma-bake command in README.md and docs/*.md" PROPERTIES TIMEOUT 120
      ENVIRONMENT "PNEUMA_NPM_DIR=${CMAKE_BINARY_DIR}/npm")
    # The synth / render / learn / demo commands of the docs, run for real (about 2 min in Release;
    # not in sanitizer builds, where they would take ten times that).
    if(NOT PNEUMA_SANITIZE)
      add_test(NAME "docs: the synth, render, learn and demo commands in README.md and docs/*.md run as written"
               COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py $<TARGET_FILE:pneuma-bake>
                       ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands_heavy --heavy)
      set_tests_properties("docs: the synth, render, learn and demo commands in README.md and docs/*.md run as written" PROPERTIES
        TIMEOUT 900 FIXTURES_REQUIRED body_template
        ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache};PNEUMA_NPM_DIR=${CMAKE_BINARY_DIR}/npm")
    endif()
  endif()
endif()

# Real characters (issue 13): the figures of docs/characters.md, measured on each character's
# own mesh by the tests' own code, for the table and the real-character tests.
if(PNEUMA_BUILD_BAKER)
  add_library(pneuma_character_support STATIC surface_measure.cpp character_variants.cpp character_figures.cpp)
  target_link_libraries(pneuma_character_support PUBLIC pneuma::baker PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(pneuma_character_support PUBLIC PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  add_executable(pneuma_character_figures character_figures_main.cpp)
  target_link_libraries(pneuma_character_figures PRIVATE pneuma_character_support)
  # The bakes onto characters nobody here made (tests/test_characters.cpp), with the shipped default
  # model; about a minute and a half in Release, so not in the sanitizer builds.
  if(NOT PNEUMA_SANITIZE)
    add_executable(pneuma_character_tests main.cpp test_characters.cpp)
    target_link_libraries(pneuma_character_tests PRIVATE pneuma_character_support doctest::doctest)
    target_compile_definitions(pneuma_character_tests PRIVATE
      PNEUMA_DEFAULT_MODEL_FILE="${CMAKE_BINARY_DIR}/share/pneuma/default_model.pnml")
    doctest_discover_tests(pneuma_character_tests TEST_PREFIX "characters: " PROPERTIES TIMEOUT 600)
  endif()
endif()

# The runtime on its WebAssembly build (PNEUMA_BUILD_WASM, cmake/PneumaWasm.cmake) under node:
# a native program writes the inputs and the native scalar reference's results
# (tests/wasm/make_wasm_fixtures.cpp), then tests/wasm/runtime_test.mjs drives the wasm module
# through its ES-module wrapper. Without emscripten the test is skipped, and fails under CI=true.
if(PNEUMA_WASM_ENABLED)
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_executable(pneuma_wasm_fixtures wasm/make_wasm_fixtures.cpp)
  target_link_libraries(pneuma_wasm_fixtures PRIVATE pneuma::runtime pneuma::baker_core nlohmann_json::nlohmann_json)
  target_compile_definitions(pneuma_wasm_fixtures PRIVATE PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  set(_wasm_fix ${CMAKE_CURRENT_BINARY_DIR}/wasm_fixtures)
  set(_recording ${PROJECT_SOURCE_DIR}/../shared/data/respiration/bio_eventrelated_100hz.csv)
  if(NOT EXISTS ${_recording})
    set(_recording "")
  endif()
  add_test(NAME "wasm: native fixtures for the node tests (assets, native scalar results, native clips)"
           COMMAND pneuma_wasm_fixtures ${_wasm_fix} ${_recording})
  set_tests_properties("wasm: native fixtures for the node tests (assets, native scalar results, native clips)" PROPERTIES
    FIXTURES_SETUP wasm_fixtures)
  add_test(NAME "wasm: the runtime's tests under node on the WebAssembly build (golden, vs native scalar, SIMD128, clips, bad assets, clip tools)"
           COMMAND ${PNEUMA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/wasm/runtime_test.mjs ${PNEUMA_STUDIO_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/data ${_wasm_fix})
  set_tests_properties("wasm: the runtime's tests under node on the WebAssembly build (golden, vs native scalar, SIMD128, clips, bad assets, clip tools)"
    PROPERTIES FIXTURES_REQUIRED wasm_fixtures TIMEOUT 120)
elseif(NOT PNEUMA_BUILD_WASM STREQUAL "OFF")
  string(REPLACE "'" "" _why "${PNEUMA_WASM_MISSING}")
  add_test(NAME "wasm: the runtime's tests under node on the WebAssembly build"
           COMMAND bash -c "source ${PROJECT_SOURCE_DIR}/scripts/skip.sh; skip 'no WebAssembly build: ${_why}'")
  set_tests_properties("wasm: the runtime's tests under node on the WebAssembly build" PROPERTIES SKIP_RETURN_CODE 77)
endif()
