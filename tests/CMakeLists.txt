# autocal's test suite. Catch2 v3 is used when installed, else v2 (Debian 12 ships 2.13, which CI
# uses; .ci/catch2-v3 runs the suite against v3).
find_package(Catch2 3 QUIET)
if(Catch2_FOUND)
  set(AUTOCAL_CATCH_MAIN_TARGET Catch2::Catch2WithMain)
else()
  find_package(Catch2 2.13 REQUIRED)
  add_library(autocal_catch_main STATIC catch_main.cpp)
  target_link_libraries(autocal_catch_main PUBLIC Catch2::Catch2)
  target_compile_features(autocal_catch_main PUBLIC cxx_std_17)
  set(AUTOCAL_CATCH_MAIN_TARGET autocal_catch_main)
  # A ctest case whose name matches no TEST_CASE must fail, not pass having run nothing: v3 does
  # so by itself (exit code 2), v2 only with --warn NoTests. (v2.13's discovery splits a name at
  # ';' into cases that match nothing, so no TEST_CASE name may contain ';'.)
  set(AUTOCAL_CATCH_DISCOVER_ARGS EXTRA_ARGS --warn NoTests)
endif()
message(STATUS "autocal tests: Catch2 ${Catch2_VERSION} (${Catch2_DIR})")
include(Catch)

# Test data copied from ../shared/data (licenses beside the files); never read from outside the tree.
set(AUTOCAL_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

# Every tests/test_*.cpp is one executable; each TEST_CASE becomes one ctest case.
file(GLOB AUTOCAL_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
foreach(source IN LISTS AUTOCAL_TEST_SOURCES)
  get_filename_component(name "${source}" NAME_WE)
  add_executable(${name} "${source}")
  target_link_libraries(${name} PRIVATE autocal::autocal ${AUTOCAL_CATCH_MAIN_TARGET})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE "AUTOCAL_TEST_DATA_DIR=\"${AUTOCAL_TEST_DATA_DIR}\"")
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)  # GCC 12 false positives on std::optional
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  file(STRINGS "${source}" split_names REGEX "TEST_CASE[A-Z_]*\\(\"[^\"]*;")
  if(split_names)
    message(WARNING "${source}: a TEST_CASE name contains ';', which Catch2 v2's "
      "catch_discover_tests splits into ctest cases that run nothing (and fail): ${split_names}")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" ${AUTOCAL_CATCH_DISCOVER_ARGS})
endforeach()

add_subdirectory(compile_fail)
add_subdirectory(consumer)

# The tool's end-to-end tests run build/bin/autocal.
if(TARGET autocal_tool AND TARGET test_cli)
  target_compile_definitions(test_cli PRIVATE "AUTOCAL_TOOL_PATH=\"$<TARGET_FILE:autocal_tool>\"")
  add_dependencies(test_cli autocal_tool)
  # test_cli also runs the example paper_configuration (its strict option parsing).
  if(TARGET paper_configuration)
    add_dependencies(test_cli paper_configuration)
  endif()
endif()
add_subdirectory(headers)
