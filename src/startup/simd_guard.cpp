// Start-up check that this CPU runs the instruction set the build targets (cmake/CrownLinkHostSimd.cmake).
//
// A build made with CROWNLINK_HOST_SIMD=ON on an AVX2 machine and copied to a CPU without AVX2 would
// otherwise stop with "Illegal instruction" at its first AVX2 instruction, often in a static initializer.
// This file is compiled without AVX (CMakeLists.txt) and linked into every program that links
// crownlink_core. Its check runs as a constructor of priority 101, before all of our C++ static
// initializers (default priority 65535; the linker orders .init_array by priority), so it is the first of
// our code to run: it names the problem and the fix on stderr and exits with 1.
//
// Only C library calls and no inline C++ library code here: an inline function this file shared with the
// files built for AVX2 might be linked as their copy, with AVX2 instructions in it.
#if defined(CROWNLINK_SIMD_GUARD_AVX2) && defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <cerrno>  // program_invocation_short_name (glibc)
#include <cstring>
#include <unistd.h>

namespace {

void write_stderr(const char* text) {
  size_t left = std::strlen(text);
  while (left > 0) {
    const ssize_t written = ::write(STDERR_FILENO, text, left);
    if (written <= 0) return;  // nothing more can be said
    text += written;
    left -= static_cast<size_t>(written);
  }
}

const char* program_name() {
#if defined(__GLIBC__)
  return program_invocation_short_name;
#else
  return "crownlink";
#endif
}

__attribute__((constructor(101))) void check_cpu_runs_this_build() {
  __builtin_cpu_init();  // constructors may run before libgcc's own CPU detection
  if (__builtin_cpu_supports("avx2")) return;
  write_stderr(program_name());
  write_stderr(
      ": this build of CrownLink uses AVX2 instructions (CROWNLINK_HOST_SIMD=ON found them on the machine that "
      "built it), and this CPU has no AVX2. Build CrownLink on this machine (scripts/run), or configure it with "
      "-DCROWNLINK_HOST_SIMD=OFF for a program that runs on any x86-64 CPU.\n");
  ::_exit(1);
}

}  // namespace
#endif  // otherwise the build targets what every CPU of its kind runs: nothing to check
