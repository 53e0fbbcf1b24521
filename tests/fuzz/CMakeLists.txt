# libFuzzer targets (CROWNLINK_BUILD_FUZZ=ON, clang only). One executable per fuzzer, each built with
# -fsanitize=fuzzer,address,undefined; crownlink_core is instrumented with fuzzer-no-link so coverage
# reaches the parsers. Run them with scripts/fuzz; see docs/reliability.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CROWNLINK_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()

set(CROWNLINK_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

if(CROWNLINK_BUILD_FUZZ)
  target_compile_options(crownlink_core PRIVATE -fsanitize=fuzzer-no-link ${CROWNLINK_FUZZ_SANITIZERS})
  target_link_options(crownlink_core INTERFACE -fsanitize=address,undefined)
  # Debian 12's clang 14 cannot compile the thickness solve's coroutine with coverage and UBSan's
  # function check together ("Cannot represent a difference across sections"): that check (calls
  # through a function pointer of the wrong type) is left out for this one file.
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/design/thickness_solve.cpp TARGET_DIRECTORY crownlink_core
                              PROPERTIES COMPILE_OPTIONS -fno-sanitize=function)
endif()

set(CROWNLINK_FUZZERS fuzz_stl fuzz_ply fuzz_obj fuzz_json fuzz_design_inputs fuzz_session)
foreach(fuzzer ${CROWNLINK_FUZZERS})
  add_executable(${fuzzer} ${CMAKE_CURRENT_SOURCE_DIR}/${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE crownlink_core)
  target_compile_options(${fuzzer} PRIVATE ${CROWNLINK_WARNINGS} -fsanitize=fuzzer ${CROWNLINK_FUZZ_SANITIZERS})
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_custom_target(crownlink-fuzzers DEPENDS ${CROWNLINK_FUZZERS})
