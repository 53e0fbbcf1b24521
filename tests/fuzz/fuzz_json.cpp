/// @file fuzz_json.cpp
/// libFuzzer entry point for crownlink::json. Any input must either parse or throw InputError (never
/// crash, hang or overflow the stack); whatever parses must survive dump -> parse unchanged, both in
/// compact and pretty form, and the dump must be stable.
/// Seed corpus: tests/fuzz/corpus/json/.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

[[noreturn]] void fail(const char* what, const std::string& text) {
  std::fprintf(stderr, "fuzz_json: %s\n%s\n", what, text.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  crownlink::json::ParseOptions options;
  options.max_size = 1u << 20;
  crownlink::json::Value value;
  try {
    value = crownlink::json::parse(text, "fuzz", options);
  } catch (const crownlink::InputError&) {
    return 0;  // rejected input is fine; any other exception escapes and is reported
  }
  for (int indent : {-1, 2}) {
    const std::string out = crownlink::json::dump(value, indent);
    crownlink::json::Value back;
    try {
      back = crownlink::json::parse(out, "dump", options);
    } catch (const crownlink::InputError& e) {
      fail(e.what(), out);
    }
    if (!(back == value)) fail("dump does not read back equal", out);
    if (crownlink::json::dump(back, indent) != out) fail("dump is not stable", out);
  }
  return 0;
}
