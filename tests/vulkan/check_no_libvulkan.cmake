# ctest helper: fails when the executable EXE records libvulkan as a NEEDED library, i.e. when
# linking pneuma::vulkan would force a link-time dependency on the Vulkan loader.
execute_process(COMMAND ${READELF} -d ${EXE} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "readelf failed on ${EXE}")
endif()
if(out MATCHES "libvulkan")
  message(FATAL_ERROR "${EXE} links libvulkan at build time:\n${out}")
endif()
message(STATUS "${EXE}: no libvulkan in NEEDED (Vulkan is loaded at run time)")
