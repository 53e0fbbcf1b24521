include(GoogleTest)

# One test file per algorithm under unit/, all in one executable; shared builders in test_helpers.*
file(GLOB CROWNLINK_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(crownlink-tests ${CROWNLINK_UNIT_TESTS})
target_link_libraries(crownlink-tests PRIVATE crownlink_core GTest::gtest GTest::gtest_main)
target_compile_options(crownlink-tests PRIVATE ${CROWNLINK_WARNINGS})
target_compile_definitions(crownlink-tests PRIVATE
  CROWNLINK_CLI_PATH="$<TARGET_FILE:crownlink-cli>"
  CROWNLINK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(crownlink-tests crownlink-cli)
gtest_discover_tests(crownlink-tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Viewer tests (camera and picking math) need glm but no window.
if(CROWNLINK_BUILD_GUI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  file(GLOB CROWNLINK_VIEWER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp)
  if(CROWNLINK_VIEWER_TESTS)
    add_executable(crownlink-viewer-tests ${CROWNLINK_VIEWER_TESTS})
    target_link_libraries(crownlink-viewer-tests PRIVATE crownlink_viewer GTest::gtest GTest::gtest_main)
    target_compile_options(crownlink-viewer-tests PRIVATE ${CROWNLINK_WARNINGS})
    gtest_discover_tests(crownlink-viewer-tests DISCOVERY_TIMEOUT 60)
  endif()
endif()

# End-to-end tests: shell scripts that run the real programs.
file(GLOB CROWNLINK_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.sh)
foreach(script ${CROWNLINK_E2E_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e.${name} COMMAND bash ${script})
  set_tests_properties(e2e.${name} PROPERTIES
    ENVIRONMENT "CROWNLINK_BUILD_DIR=${CMAKE_BINARY_DIR};CROWNLINK_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

if(CROWNLINK_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  file(GLOB CROWNLINK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(CROWNLINK_BENCH_SOURCES)
    add_executable(crownlink-bench ${CROWNLINK_BENCH_SOURCES})
    target_link_libraries(crownlink-bench PRIVATE crownlink_core benchmark::benchmark)
    target_compile_options(crownlink-bench PRIVATE ${CROWNLINK_WARNINGS})
  endif()
endif()

if(CROWNLINK_BUILD_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
