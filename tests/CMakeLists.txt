include(GoogleTest)

# One test file per algorithm under unit/, all in one executable; shared builders in test_helpers.*
file(GLOB CROWNLINK_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(crownlink-tests ${CROWNLINK_UNIT_TESTS})
target_link_libraries(crownlink-tests PRIVATE crownlink_core GTest::gtest GTest::gtest_main)
target_compile_options(crownlink-tests PRIVATE ${CROWNLINK_WARNINGS})
target_compile_definitions(crownlink-tests PRIVATE
  CROWNLINK_CLI_PATH="$<TARGET_FILE:crownlink-cli>"
  CROWNLINK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CROWNLINK_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(crownlink-tests crownlink-cli)
gtest_discover_tests(crownlink-tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Viewer tests (camera and picking math, the GUI's engine thread) need glm but no window.
if(CROWNLINK_BUILD_GUI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  file(GLOB CROWNLINK_VIEWER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp)
  if(CROWNLINK_VIEWER_TESTS)
    # The GUI's engine thread needs no window either: tested here with its own source.
    add_executable(crownlink-viewer-tests ${CROWNLINK_VIEWER_TESTS} ${CMAKE_SOURCE_DIR}/src/app/session_worker.cpp)
    target_include_directories(crownlink-viewer-tests PRIVATE ${CMAKE_SOURCE_DIR}/src/app)
    target_link_libraries(crownlink-viewer-tests PRIVATE crownlink_viewer GTest::gtest GTest::gtest_main)
    target_compile_options(crownlink-viewer-tests PRIVATE ${CROWNLINK_WARNINGS})
    gtest_discover_tests(crownlink-viewer-tests DISCOVERY_TIMEOUT 60)
  endif()
endif()

# Every tracked C++ source formatted as .clang-format says (scripts/check-format), where clang-format is
# installed (scripts/test installs it).
find_program(CROWNLINK_CLANG_FORMAT NAMES clang-format clang-format-14)
if(CROWNLINK_CLANG_FORMAT)
  add_test(NAME format COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-format)
  set_tests_properties(format PROPERTIES ENVIRONMENT "CLANG_FORMAT=${CROWNLINK_CLANG_FORMAT}" TIMEOUT 300)
else()
  message(STATUS "clang-format not found: the format test is not registered")
endif()

# End-to-end tests: shell scripts that run the real programs.
file(GLOB CROWNLINK_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.sh)
foreach(script ${CROWNLINK_E2E_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e.${name} COMMAND bash ${script})
  set_tests_properties(e2e.${name} PROPERTIES
    # XDG_STATE_HOME: a GUI test that sets no CROWNLINK_STATE_DIR of its own still keeps its recovery
    # files (src/app/recovery.h) out of the user's home.
    # CROWNLINK_SIMD, CROWNLINK_SANITIZED: what the build targets (cmake/CrownLinkHostSimd.cmake) and
    # whether it has the sanitizers, for simd_guard.sh.
    ENVIRONMENT "CROWNLINK_BUILD_DIR=${CMAKE_BINARY_DIR};CROWNLINK_SOURCE_DIR=${CMAKE_SOURCE_DIR};XDG_STATE_HOME=${CMAKE_BINARY_DIR}/e2e-state/${name};CROWNLINK_SIMD=${CROWNLINK_SIMD_NAME};CROWNLINK_SANITIZED=$<BOOL:${CROWNLINK_SANITIZE}>"
    TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# Fuzz inputs replayed in every run (docs/reliability.md): the seeds (tests/fuzz/corpus/<name>/) and every
# input that once failed (tests/fuzz/regressions/<name>/) go once through the fuzz target's
# LLVMFuzzerTestOneInput. Normally a plain main() (fuzz/replay_main.cpp) drives the same source file, so
# gcc builds replay them too; in the libFuzzer tree the fuzzers themselves replay (-runs=0).
# With them the inputs the fuzzers found (fuzz/corpus-found.tar.xz, refreshed by scripts/fuzz-merge),
# unpacked into the build tree at every configure.
set(CROWNLINK_FUZZ_NAMES stl ply obj json design_inputs session)
set(CROWNLINK_FUZZ_FOUND_ARCHIVE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus-found.tar.xz)
set(CROWNLINK_FUZZ_FOUND ${CMAKE_BINARY_DIR}/fuzz-corpus-found)
file(REMOVE_RECURSE ${CROWNLINK_FUZZ_FOUND})
if(EXISTS ${CROWNLINK_FUZZ_FOUND_ARCHIVE})
  file(ARCHIVE_EXTRACT INPUT ${CROWNLINK_FUZZ_FOUND_ARCHIVE} DESTINATION ${CROWNLINK_FUZZ_FOUND})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CROWNLINK_FUZZ_FOUND_ARCHIVE})
endif()
foreach(name ${CROWNLINK_FUZZ_NAMES})
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${name})
  if(IS_DIRECTORY ${CROWNLINK_FUZZ_FOUND}/${name})
    list(APPEND inputs ${CROWNLINK_FUZZ_FOUND}/${name})
  endif()
  if(CROWNLINK_BUILD_FUZZ)
    add_test(NAME fuzz_replay.${name} COMMAND fuzz_${name} -runs=0 ${inputs})
  else()
    add_executable(crownlink-replay-${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_${name}.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay_main.cpp)
    target_link_libraries(crownlink-replay-${name} PRIVATE crownlink_core)
    target_compile_options(crownlink-replay-${name} PRIVATE ${CROWNLINK_WARNINGS})
    add_test(NAME fuzz_replay.${name} COMMAND crownlink-replay-${name} ${inputs})
  endif()
  set_tests_properties(fuzz_replay.${name} PROPERTIES TIMEOUT 300)
endforeach()

if(CROWNLINK_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  file(GLOB CROWNLINK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(CROWNLINK_BENCH_SOURCES)
    add_executable(crownlink-bench ${CROWNLINK_BENCH_SOURCES})
    target_link_libraries(crownlink-bench PRIVATE crownlink_core benchmark::benchmark)
    target_compile_options(crownlink-bench PRIVATE ${CROWNLINK_WARNINGS})
    # The suite runs (rows register, the molar designs): two rows, briefly. Timings are not checked.
    add_test(NAME bench.google_smoke
             COMMAND crownlink-bench "--benchmark_filter=^(DmffdCrown|ThicknessExact)/molar_16/"
                     --benchmark_min_time=0.01)
    set_tests_properties(bench.google_smoke PROPERTIES TIMEOUT 600)
  endif()
endif()

if(CROWNLINK_BUILD_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
