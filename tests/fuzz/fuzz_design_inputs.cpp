/// @file fuzz_design_inputs.cpp
/// libFuzzer entry point for the design input readers: the input is parsed as JSON and the value is fed
/// to edits_from_json, params_from_json and landmarks_from_json. Each must either accept it or throw
/// InputError (never crash, hang or trip a sanitizer).
/// Seed corpus: tests/fuzz/corpus/design_inputs/.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/design/design_params.h>
#include <crownlink/design/edits.h>
#include <crownlink/frame/landmarks.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  crownlink::json::ParseOptions options;
  options.max_size = 1u << 20;
  crownlink::json::Value value;
  try {
    value = crownlink::json::parse(text, "fuzz", options);
  } catch (const crownlink::InputError&) {
    return 0;
  }
  try {
    const auto edits = crownlink::edits_from_json(value, "fuzz-edits");
    for (const auto& e : edits) (void)e.describe();
    (void)crownlink::edits_to_json(edits);
  } catch (const crownlink::InputError&) {
  }
  try {
    const crownlink::DesignParams params = crownlink::params_from_json(value, {}, "fuzz-params");
    (void)crownlink::params_to_json(params);
  } catch (const crownlink::InputError&) {
  }
  try {
    (void)crownlink::landmarks_from_json(value, "fuzz-landmarks");
  } catch (const crownlink::InputError&) {
  }
  return 0;
}
