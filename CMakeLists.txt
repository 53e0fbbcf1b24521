cmake_minimum_required(VERSION 3.20)
project(CrownLink VERSION 0.1.0 LANGUAGES CXX)

# CrownLink: crown-and-abutment design by Linkage-FFD. See docs/architecture.md.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CROWNLINK_BUILD_GUI "Build the crownlink GUI program" ON)
option(CROWNLINK_BUILD_TESTS "Build the unit tests" ON)
option(CROWNLINK_BUILD_BENCH "Build crownlink-bench (Google Benchmark)" ON)
option(CROWNLINK_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(CROWNLINK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CROWNLINK_COVERAGE "Build with gcov line coverage (scripts/coverage)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CrownLinkDependencies)
include(CrownLinkHostSimd)  # before any target: -mavx2 for all of them, or for none

if(MSVC)
  set(CROWNLINK_WARNINGS /W4)
else()
  set(CROWNLINK_WARNINGS -Wall -Wextra -Wpedantic)
endif()
if(CROWNLINK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CROWNLINK_COVERAGE)
  # Atomic counters: the engine's thread pool runs the same lines on both cores.
  add_compile_options(--coverage -fprofile-update=atomic)
  add_link_options(--coverage)
endif()

# ---- crownlink_core: no GL, no GLFW, no ImGui --------------------------------------------------------
file(GLOB_RECURSE CROWNLINK_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/frame/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/deform/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/design/*.cpp)
add_library(crownlink_core STATIC ${CROWNLINK_CORE_SOURCES})
target_include_directories(crownlink_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crownlink_core PUBLIC Eigen3::Eigen PRIVATE OpenMeshCore nanoflann::nanoflann Threads::Threads)
target_compile_options(crownlink_core PRIVATE ${CROWNLINK_WARNINGS})
target_compile_definitions(crownlink_core PUBLIC
  CROWNLINK_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets"
  CROWNLINK_SHARED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared")
target_compile_definitions(crownlink_core PRIVATE CROWNLINK_SIMD_NAME="${CROWNLINK_SIMD_NAME}")
set_target_properties(crownlink_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The inner loops of the distance queries bound four children (or a leaf's triangles) at once: GCC's
# vectorizer turns their min/max/abs/sqrt into vector instructions only when sqrt need not set errno and
# FP exceptions need not trap. Neither flag changes a computed value (no reassociation, not fast-math);
# docs/performance.md measures what they bring.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(crownlink_core PRIVATE -fno-math-errno -fno-trapping-math)
endif()
# Every program linking the core first checks that the CPU runs what the build targets (a clear message
# instead of "Illegal instruction" when an AVX2 build is copied to a CPU without AVX2). Its object is a
# source of every consumer, so the linker keeps it (an archive member nothing refers to would be dropped).
add_library(crownlink_simd_guard OBJECT src/startup/simd_guard.cpp)
target_compile_options(crownlink_simd_guard PRIVATE ${CROWNLINK_WARNINGS})
if(CROWNLINK_SIMD_NAME STREQUAL "avx2")
  target_compile_options(crownlink_simd_guard PRIVATE -mno-avx)  # after -mavx2: the check itself runs anywhere
  target_compile_definitions(crownlink_simd_guard PRIVATE CROWNLINK_SIMD_GUARD_AVX2)
endif()
target_sources(crownlink_core INTERFACE $<TARGET_OBJECTS:crownlink_simd_guard>)

# ---- crownlink-cli -------------------------------------------------------------------------------------
file(GLOB CROWNLINK_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(crownlink-cli ${CROWNLINK_CLI_SOURCES})
target_link_libraries(crownlink-cli PRIVATE crownlink_core)
target_compile_options(crownlink-cli PRIVATE ${CROWNLINK_WARNINGS})

# ---- crownlink (GUI) -----------------------------------------------------------------------------------
if(CROWNLINK_BUILD_GUI)
  file(GLOB_RECURSE CROWNLINK_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/viewer/*.cpp)
  add_library(crownlink_viewer STATIC ${CROWNLINK_VIEWER_SOURCES})
  target_link_libraries(crownlink_viewer PUBLIC crownlink_core glm::glm imgui::imgui glfw OpenGL::GL)
  target_compile_definitions(crownlink_viewer PUBLIC
    CROWNLINK_SHADER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/shaders" GL_GLEXT_PROTOTYPES=1)
  target_compile_options(crownlink_viewer PRIVATE ${CROWNLINK_WARNINGS})

  file(GLOB CROWNLINK_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/app/*.cpp)
  add_executable(crownlink ${CROWNLINK_APP_SOURCES})
  target_link_libraries(crownlink PRIVATE crownlink_viewer)
  target_compile_options(crownlink PRIVATE ${CROWNLINK_WARNINGS})
endif()

# ---- tools ---------------------------------------------------------------------------------------------
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/generate_teeth/generate_teeth.cpp)
  file(GLOB CROWNLINK_GEN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/generate_teeth/*.cpp)
  add_executable(crownlink-generate-teeth ${CROWNLINK_GEN_SOURCES})
  target_link_libraries(crownlink-generate-teeth PRIVATE crownlink_core)
  target_compile_options(crownlink-generate-teeth PRIVATE ${CROWNLINK_WARNINGS})
endif()
# Can the thickness requirement be met at all on a crown, per classification rule (docs/algorithms/lffd.md)
add_executable(crownlink-requirement-feasibility tools/requirement_feasibility/requirement_feasibility.cpp)
target_link_libraries(crownlink-requirement-feasibility PRIVATE crownlink_core)
target_compile_options(crownlink-requirement-feasibility PRIVATE ${CROWNLINK_WARNINGS})
# The design engine's outcome summed over 16 states per crown, for judging a solve change (docs/algorithms/lffd.md)
add_executable(crownlink-edit-sweep tools/edit_sweep/edit_sweep.cpp)
target_link_libraries(crownlink-edit-sweep PRIVATE crownlink_core)
target_compile_options(crownlink-edit-sweep PRIVATE ${CROWNLINK_WARNINGS})

# ---- tests, benchmarks, fuzzers ------------------------------------------------------------------------
if(CROWNLINK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
