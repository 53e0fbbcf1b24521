# CROWNLINK_HOST_SIMD: compile everything for AVX2 when the compiler takes -mavx2 and the build host runs
# AVX2 code (scripts/run and scripts/test build on the machine that runs the programs). The distance
# queries' float bounds then take eight lanes instead of four: the molar's exact thickness 8.5 -> 7.7 ms,
# its update 104 -> 100 ms in paired bench runs (docs/performance.md). -mavx2 alone does not enable FMA, and GCC does not
# reassociate without -ffast-math, so every computed value is the same as without it (the designs are
# byte-identical). Every target gets the flag, so Eigen's alignment agrees across translation units.
# Set it OFF for a binary meant to run on other machines. Sets CROWNLINK_SIMD_NAME ("avx2" or "baseline").
include(CheckCXXSourceRuns)

option(CROWNLINK_HOST_SIMD "Compile for AVX2 when the build host runs it (the same values; OFF for a portable binary)" ON)
set(CROWNLINK_SIMD_NAME "baseline")
if(CROWNLINK_HOST_SIMD AND NOT MSVC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(CMAKE_REQUIRED_FLAGS "-mavx2")
  check_cxx_source_runs([=[
    #include <immintrin.h>
    int main() {
      if (!__builtin_cpu_supports("avx2")) return 1;
      volatile int seed = 3;
      const __m256i a = _mm256_set1_epi32(seed);
      const __m256i b = _mm256_add_epi32(a, a);  // an AVX2 instruction, executed
      return _mm256_extract_epi32(b, 5) == 6 ? 0 : 1;
    }]=] CROWNLINK_HOST_RUNS_AVX2)
  unset(CMAKE_REQUIRED_FLAGS)
  if(CROWNLINK_HOST_RUNS_AVX2)
    add_compile_options(-mavx2)
    set(CROWNLINK_SIMD_NAME "avx2")
  endif()
endif()
message(STATUS "CrownLink SIMD: ${CROWNLINK_SIMD_NAME} (CROWNLINK_HOST_SIMD=${CROWNLINK_HOST_SIMD})")
