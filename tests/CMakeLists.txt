find_package(doctest CONFIG REQUIRED)
include(doctest)

# Runtime and asset tests: the runtime plus the header-only-dependency asset writer
# (pneuma::baker_core), so this binary also cross-builds for AArch64 and runs under qemu.
add_executable(pneuma_tests
  main.cpp test_container.cpp test_baked.cpp test_simd.cpp test_alloc.cpp test_malformed.cpp test_golden.cpp
  test_clip_runtime.cpp test_clip_format.cpp test_breath.cpp test_clip_import.cpp test_clip_gltf.cpp)
target_link_libraries(pneuma_tests PRIVATE pneuma::runtime pneuma::baker_core doctest::doctest)
target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
if(PNEUMA_NO_SIMD)
  target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_NO_SIMD)
endif()
doctest_discover_tests(pneuma_tests TEST_PREFIX "runtime: ")

# Tool and baker tests.
if(PNEUMA_BUILD_BAKER)
  add_executable(pneuma_tool_tests main.cpp test_tool.cpp test_clip_tool.cpp test_clip_gltf_write.cpp test_bake.cpp test_compress.cpp)
  target_link_libraries(pneuma_tool_tests PRIVATE pneuma::baker doctest::doctest)
  target_compile_definitions(pneuma_tool_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>"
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
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>")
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
  add_executable(pneuma_learn_tests main.cpp test_learn.cpp test_learn_synth.cpp test_learn_tool.cpp)
  target_link_libraries(pneuma_learn_tests PRIVATE pneuma_corpus_fixture doctest::doctest)
  target_compile_definitions(pneuma_learn_tests PRIVATE PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>"
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_dependencies(pneuma_learn_tests pneuma-bake)
  doctest_discover_tests(pneuma_learn_tests TEST_PREFIX "learn: " PROPERTIES
    ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}" FIXTURES_REQUIRED body_template)
  add_executable(pneuma_make_corpus make_corpus.cpp)
  target_link_libraries(pneuma_make_corpus PRIVATE pneuma_corpus_fixture)

  # Reader limits and fuzzer regressions (tests/fuzz), huge and absurd inputs, partly unreadable
  # corpora (--skip-bad), and the kill test (bake and learn killed at random points: old file or
  # new one, never a partial one); docs/reliability.md. Small and fast.
  add_executable(pneuma_input_tests main.cpp test_input_limits.cpp test_reliability.cpp)
  target_link_libraries(pneuma_input_tests PRIVATE pneuma_corpus_fixture nlohmann_json::nlohmann_json doctest::doctest)
  target_compile_definitions(pneuma_input_tests PRIVATE PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>")
  add_dependencies(pneuma_input_tests pneuma-bake)
  doctest_discover_tests(pneuma_input_tests TEST_PREFIX "input: ")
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

# glTF output through the Khronos glTF Validator (installed with npm by the script; skipped
# when node/npm are missing or offline).
if(PNEUMA_BUILD_BAKER)
  add_test(NAME "tool: glTF output passes the Khronos glTF Validator"
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/validate-gltf.sh $<TARGET_FILE:pneuma_tool_tests> ${CMAKE_BINARY_DIR}/npm)
  set_tests_properties("tool: glTF output passes the Khronos glTF Validator" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The demo's output, made once (a fixture) for the page checks below: build/tests/demo/.
  set(_demo_dir ${CMAKE_CURRENT_BINARY_DIR}/demo)
  add_test(NAME "demo: pneuma-bake demo writes the page (fixture for the demo checks)"
           COMMAND pneuma-bake demo --quiet --out ${_demo_dir})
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
    SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED demo_output)
endif()

# The default model that ships with pneuma-bake (baker/CMakeLists.txt, learned at build time)
# is reproducible: the same pipeline run again gives the same bytes.
if(PNEUMA_BUILD_BAKER AND PNEUMA_BUILD_DEFAULT_MODEL)
  add_test(NAME "default model: synth + learn again, and demo --relearn, give the shipped default_model.pnml byte for byte"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/default_model_check.sh $<TARGET_FILE:pneuma-bake>
                   ${CMAKE_BINARY_DIR}/share/pneuma/default_model.pnml ${CMAKE_CURRENT_BINARY_DIR}/default_model_regen)
  set_tests_properties("default model: synth + learn again, and demo --relearn, give the shipped default_model.pnml byte for byte" PROPERTIES
    TIMEOUT 300 FIXTURES_REQUIRED body_template ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}")
endif()

# Every pneuma-bake command shown in README.md and docs/*.md: options checked against the
# tool's usage, and run for real where the test can prepare the inputs in seconds; a second test
# runs the heavy ones (synth, render, learn, demo).
if(PNEUMA_BUILD_BAKER)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME "docs: every pneuma-bake command in README.md and docs/*.md"
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py $<TARGET_FILE:pneuma-bake>
                     ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands)
    set_tests_properties("docs: every pneuma-bake command in README.md and docs/*.md" PROPERTIES TIMEOUT 120)
    # The synth / render / learn / demo commands of the docs, run for real (about 2 min in Release;
    # not in sanitizer builds, where they would take ten times that).
    if(NOT PNEUMA_SANITIZE)
      add_test(NAME "docs: the synth, render, learn and demo commands in README.md and docs/*.md run as written"
               COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py $<TARGET_FILE:pneuma-bake>
                       ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands_heavy --heavy)
      set_tests_properties("docs: the synth, render, learn and demo commands in README.md and docs/*.md run as written" PROPERTIES
        TIMEOUT 900 FIXTURES_REQUIRED body_template ENVIRONMENT "PNEUMA_TEMPLATE_CACHE=${_template_cache}")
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
endif()
