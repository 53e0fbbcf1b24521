#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <unistd.h>

using namespace crownlink;
using crownlink::json::Value;

namespace {

/// The message of the InputError that parse(text, source) throws ("" when it does not throw).
std::string parse_error(std::string_view text, std::string_view source = "t.json",
                        const json::ParseOptions& options = {}) {
  try {
    (void)json::parse(text, source, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

Value round_trip(const Value& v, int indent) {
  return json::parse(json::dump(v, indent));
}

}  // namespace

// ---- round trips ------------------------------------------------------------------------------------

TEST(JsonRoundTrip, NestedDocumentSurvivesPrettyAndCompactDumps) {
  const std::string text = R"({
    "version": 3,
    "name": "crown \"46\"\n",
    "params": {"cement_gap": 0.025, "min_thickness": 0.5, "flags": [true, false, null]},
    "edits": [
      {"handle": 12, "delta": [0.1, -0.2, 3e-5]},
      {"handle": 7, "delta": [], "meta": {}}
    ],
    "empty": "",
    "unicode": "Zahn \u00fc \ud83e\uddb7"
  })";
  const Value v = json::parse(text);
  ASSERT_TRUE(v.is_object());
  EXPECT_EQ(v.size(), 6u);
  EXPECT_EQ(v.at("version").as_int(), 3);
  EXPECT_EQ(v.at("name").as_string(), "crown \"46\"\n");
  EXPECT_DOUBLE_EQ(v.at("params").at("cement_gap").as_number(), 0.025);
  EXPECT_EQ(v.at("edits").as_array()[1].at("handle").as_int(), 7);
  EXPECT_EQ(v.at("unicode").as_string(), "Zahn \xC3\xBC \xF0\x9F\xA6\xB7");

  for (int indent : {-1, 0, 2, 4}) {
    const std::string out = json::dump(v, indent);
    const Value back = json::parse(out);
    EXPECT_EQ(back, v) << "indent " << indent << ":\n" << out;
    EXPECT_EQ(json::dump(back, indent), out) << "dump is not stable for indent " << indent;
  }
  // Insertion order is kept.
  const auto& members = v.as_object();
  EXPECT_EQ(members.front().first, "version");
  EXPECT_EQ(members.back().first, "unicode");
}

TEST(JsonRoundTrip, CompactAndPrettyFormats) {
  Value v = Value::object();
  v["a"] = 1;
  v["b"].push_back(true);
  v["b"].push_back(Value());
  v["c"] = Value::object();
  v["d"] = Value::array();
  EXPECT_EQ(json::dump(v, -1), R"({"a":1,"b":[true,null],"c":{},"d":[]})");
  EXPECT_EQ(json::dump(v, 2), "{\n  \"a\": 1,\n  \"b\": [\n    true,\n    null\n  ],\n  \"c\": {},\n  \"d\": []\n}");
  EXPECT_EQ(json::dump(Value(Value::Array{Value(1), Value(2)}), 0), "[\n1,\n2\n]");
}

TEST(JsonRoundTrip, HardDoublesReadBackBitForBit) {
  const double values[] = {0.1,
                           1e-300,
                           5e-324,
                           1.7976931348623157e308,
                           -1.7976931348623157e308,
                           -0.0,
                           2.2250738585072014e-308,
                           1.0 / 3.0,
                           123456789.123456789,
                           9007199254740993.0,
                           1e20,
                           -12.0,
                           3.0};
  for (double d : values) {
    const std::string text = json::dump(Value(d));
    const double back = json::parse(text).as_number();
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(d)) << text;
    EXPECT_EQ(std::signbit(back), std::signbit(d)) << text;
  }
  EXPECT_EQ(json::dump(Value(3)), "3");
  EXPECT_EQ(json::dump(Value(-12)), "-12");
  EXPECT_EQ(json::dump(Value(0.1)), "0.1");
  EXPECT_EQ(json::dump(Value(-0.0)), "-0");
  EXPECT_EQ(json::dump(Value(9007199254740992.0)), "9007199254740992");
  EXPECT_EQ(json::dump(Value(1e20)), "1e+20");
}

TEST(JsonRoundTrip, NonFiniteNumbersAreWrittenAsNull) {
  EXPECT_EQ(json::dump(Value(std::numeric_limits<double>::quiet_NaN())), "null");
  EXPECT_EQ(json::dump(Value(std::numeric_limits<double>::infinity())), "null");
  EXPECT_EQ(json::dump(Value(-std::numeric_limits<double>::infinity())), "null");
}

TEST(JsonRoundTrip, ControlCharactersAreEscaped) {
  const std::string s = std::string("a\x01\x1f\t\b\f\r\n\"\\/") + '\0' + "z\x7f";
  const std::string out = json::dump(Value(s));
  EXPECT_EQ(out, "\"a\\u0001\\u001f\\t\\b\\f\\r\\n\\\"\\\\/\\u0000z\x7f\"");
  EXPECT_EQ(json::parse(out).as_string(), s);
}

TEST(JsonRoundTrip, InvalidUtf8InBuiltStringsIsReplacedSoOutputStaysValid) {
  const std::string out = json::dump(Value(std::string("ok\xFF\xC3")));
  EXPECT_EQ(out, "\"ok\\ufffd\\ufffd\"");
  EXPECT_EQ(json::parse(out).as_string(), "ok\xEF\xBF\xBD\xEF\xBF\xBD");
}

TEST(JsonRoundTrip, Vec3ConstructorAndAccessor) {
  const Vec3 p(1.5, -2.0, 1e-9);
  const Value v(p);
  ASSERT_TRUE(v.is_array());
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(json::dump(v, -1), "[1.5,-2,1e-09]");
  EXPECT_EQ(round_trip(v, 2).as_vec3(), p);
}

TEST(JsonRoundTrip, ParseFileUsesThePathAsSource) {
  // Unique per process: other build folders may run the same test at the same time.
  const auto dir = std::filesystem::temp_directory_path() / ("crownlink_test_json_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.json").string();
  const std::string bad = (dir / "edits.json").string();
  std::ofstream(good) << R"({"x": [1, 2, 3]})";
  std::ofstream(bad) << "[\n  1,\n  2\n  3\n]";
  EXPECT_EQ(json::parse_file(good).at("x").as_vec3(), Vec3(1, 2, 3));
  EXPECT_EQ(error_of([&] { (void)json::parse_file(bad); }), bad + ":4:3: expected ',' or ']' in array");
  const std::string missing = (dir / "missing.json").string();
  EXPECT_NE(error_of([&] { (void)json::parse_file(missing); }).find(missing), std::string::npos);
  json::ParseOptions tiny;
  tiny.max_size = 4;
  EXPECT_EQ(error_of([&] { (void)json::parse_file(good, tiny); }),
            good + ":1:1: document too large (16 bytes, limit 4)");
  std::filesystem::remove_all(dir);
}

// ---- the parser: accepted input ---------------------------------------------------------------------

TEST(JsonParse, ScalarsAndWhitespace) {
  EXPECT_TRUE(json::parse(" \t\r\n null \n").is_null());
  EXPECT_TRUE(json::parse("true").as_bool());
  EXPECT_FALSE(json::parse("false").as_bool());
  EXPECT_EQ(json::parse("\"\"").as_string(), "");
  EXPECT_EQ(json::parse("0").as_number(), 0.0);
  EXPECT_TRUE(std::signbit(json::parse("-0").as_number()));
  EXPECT_EQ(json::parse("-12.5e+2").as_number(), -1250.0);
  EXPECT_EQ(json::parse("1E-2").as_number(), 0.01);
  EXPECT_EQ(json::parse("[]").size(), 0u);
  EXPECT_EQ(json::parse("{}").size(), 0u);
  EXPECT_TRUE(json::parse("{}").is_object());
  EXPECT_EQ(json::parse("\xEF\xBB\xBF[1]").size(), 1u);  // a leading BOM is ignored
}

TEST(JsonParse, UnderflowRoundsToZeroButOverflowIsAnError) {
  EXPECT_EQ(json::parse("1e-400").as_number(), 0.0);
  EXPECT_TRUE(std::signbit(json::parse("-1e-400").as_number()));
  EXPECT_EQ(json::parse("0.0000000000000000000000000001e-300").as_number(), 0.0);
  EXPECT_EQ(json::parse("4.9406564584124654e-324").as_number(), 5e-324);
  EXPECT_EQ(parse_error("[1e309]"), "t.json:1:2: number out of range");
  EXPECT_EQ(parse_error("-1e400"), "t.json:1:1: number out of range");
  EXPECT_EQ(parse_error("0.000001e320"), "t.json:1:1: number out of range");
  EXPECT_EQ(parse_error("1e99999999999999999999999"), "t.json:1:1: number out of range");
  EXPECT_EQ(json::parse("1e-99999999999999999999999").as_number(), 0.0);
}

TEST(JsonParse, UnicodeEscapes) {
  EXPECT_EQ(json::parse(R"("\u0041\u00e9\u20AC")").as_string(), "A\xC3\xA9\xE2\x82\xAC");
  EXPECT_EQ(json::parse(R"("\ud83d\ude00")").as_string(), "\xF0\x9F\x98\x80");  // U+1F600
  EXPECT_EQ(json::parse(R"("\uDBFF\uDFFF")").as_string(), "\xF4\x8F\xBF\xBF");  // U+10FFFF
  EXPECT_EQ(json::parse(R"("\u0000")").as_string(), std::string(1, '\0'));
  EXPECT_EQ(json::parse(R"("\"\\\/\b\f\n\r\t")").as_string(), "\"\\/\b\f\n\r\t");
  // Raw UTF-8 passes through unchanged.
  EXPECT_EQ(json::parse("\"\xE2\x82\xAC \xF0\x9F\x98\x80\"").as_string(), "\xE2\x82\xAC \xF0\x9F\x98\x80");
}

TEST(JsonParse, LargeObjectsStillDetectDuplicates) {
  std::string text = "{";
  for (int i = 0; i < 1000; ++i) text += "\"k" + std::to_string(i) + "\":" + std::to_string(i) + ",";
  EXPECT_EQ(json::parse(text.substr(0, text.size() - 1) + "}").size(), 1000u);
  EXPECT_EQ(parse_error(text + "\"k500\":1}"),
            "t.json:1:" + std::to_string(text.size() + 1) + ": duplicate key \"k500\"");
}

// ---- the parser: every error class with its line:col ------------------------------------------------

TEST(JsonErrors, StructureErrorsNameLineAndColumn) {
  EXPECT_EQ(parse_error("{\n  \"a\": [1,\n   2 3]\n}", "edits.json"), "edits.json:3:6: expected ',' or ']' in array");
  EXPECT_EQ(parse_error("{\"a\": 1 \"b\": 2}"), "t.json:1:9: expected ',' or '}' in object");
  EXPECT_EQ(parse_error("{\"a\" 1}"), "t.json:1:6: expected ':' after object key, found '1'");
  EXPECT_EQ(parse_error("{1: 2}"), "t.json:1:2: expected a string key in object, found '1'");
  EXPECT_EQ(parse_error("{\"a\": 1,}"), "t.json:1:9: expected a string key in object, found '}'");
  EXPECT_EQ(parse_error("[1,]"), "t.json:1:4: unexpected ']', expected a value");
  EXPECT_EQ(parse_error("[1"), "t.json:1:3: unexpected end of input in array, expected ',' or ']'");
  EXPECT_EQ(parse_error("{\"a\":1"), "t.json:1:7: unexpected end of input in object, expected ',' or '}'");
  EXPECT_EQ(parse_error("{\"a\""), "t.json:1:5: unexpected end of input in object, expected ':'");
  EXPECT_EQ(parse_error("{"), "t.json:1:2: unexpected end of input in object, expected a string key");
  EXPECT_EQ(parse_error(""), "t.json:1:1: unexpected end of input, expected a value");
  EXPECT_EQ(parse_error("  \n "), "t.json:2:2: unexpected end of input, expected a value");
  EXPECT_EQ(parse_error("[1] x"), "t.json:1:5: unexpected 'x' after the document");
  EXPECT_EQ(parse_error("{} {}"), "t.json:1:4: unexpected '{' after the document");
  EXPECT_EQ(parse_error("1 2"), "t.json:1:3: unexpected '2' after the document");
  EXPECT_EQ(parse_error("[\x01]"), "t.json:1:2: unexpected byte 0x01, expected a value");
  EXPECT_EQ(parse_error("\xEF\xBB\xBF\xEF\xBB\xBF"), "t.json:1:2: unexpected byte 0xEF, expected a value");
}

TEST(JsonErrors, LinesCountLineFeedsIncludingCrLf) {
  EXPECT_EQ(parse_error("[\r\n1 2]"), "t.json:2:3: expected ',' or ']' in array");
  EXPECT_EQ(parse_error("\n\n\n   }"), "t.json:4:4: unexpected '}', expected a value");
  EXPECT_EQ(parse_error("[1,\n", "edits.json"), "edits.json:2:1: unexpected end of input, expected a value");
}

TEST(JsonErrors, ColumnsCountCodePointsNotBytes) {
  EXPECT_EQ(parse_error("[\"\xC3\xBC\xC3\xBC\" x]"), "t.json:1:7: expected ',' or ']' in array");
}

TEST(JsonErrors, LiteralErrors) {
  EXPECT_EQ(parse_error("tru"),
            "t.json:1:1: invalid literal 'tru', expected a value (true, false, null, a "
            "number, a string, an array or an object)");
  EXPECT_EQ(parse_error("[NaN]").substr(0, 28), "t.json:1:2: invalid literal ");
  EXPECT_NE(parse_error("[NaN]").find("'NaN'"), std::string::npos);
  EXPECT_NE(parse_error("Infinity").find("'Infinity'"), std::string::npos);
  EXPECT_NE(parse_error("[-Infinity]").find("1:3: invalid number: expected a digit after '-'"), std::string::npos);
  EXPECT_EQ(parse_error("truex"), "t.json:1:5: unexpected 'x' after the document");
  EXPECT_EQ(parse_error("nul"), parse_error("nul"));
  EXPECT_FALSE(parse_error("True").empty());
  EXPECT_FALSE(parse_error("'a'").empty());
}

TEST(JsonErrors, NumberGrammar) {
  EXPECT_EQ(parse_error("01"), "t.json:1:1: invalid number: leading zeros are not allowed");
  EXPECT_EQ(parse_error("[-012]"), "t.json:1:2: invalid number: leading zeros are not allowed");
  EXPECT_EQ(parse_error("+1"), "t.json:1:1: unexpected '+', expected a value");
  EXPECT_EQ(parse_error(".5"), "t.json:1:1: unexpected '.', expected a value");
  EXPECT_EQ(parse_error("1."), "t.json:1:3: invalid number: expected a digit after '.'");
  EXPECT_EQ(parse_error("1.e5"), "t.json:1:3: invalid number: expected a digit after '.'");
  EXPECT_EQ(parse_error("1e"), "t.json:1:3: invalid number: expected a digit in the exponent");
  EXPECT_EQ(parse_error("1e+"), "t.json:1:4: invalid number: expected a digit in the exponent");
  EXPECT_EQ(parse_error("-"), "t.json:1:2: invalid number: expected a digit after '-'");
  EXPECT_EQ(parse_error("- 1"), "t.json:1:2: invalid number: expected a digit after '-'");
  EXPECT_EQ(parse_error("0x10"), "t.json:1:2: unexpected 'x' after the document");
  EXPECT_EQ(parse_error("1.5.2"), "t.json:1:4: unexpected '.' after the document");
}

TEST(JsonErrors, StringErrors) {
  EXPECT_EQ(parse_error("[\"abc"), "t.json:1:2: unterminated string");
  EXPECT_EQ(parse_error("\"abc\\"), "t.json:1:1: unterminated string");
  EXPECT_EQ(parse_error("\"a\nb\""), "t.json:1:3: control character byte 0x0A in string (must be escaped)");
  EXPECT_EQ(parse_error("\"a\tb\""), "t.json:1:3: control character byte 0x09 in string (must be escaped)");
  EXPECT_EQ(parse_error(R"("a\x")"), "t.json:1:3: invalid escape '\\x' in string");
  EXPECT_EQ(parse_error(R"("\u12G4")"), "t.json:1:2: invalid \\u escape: expected 4 hex digits");
  EXPECT_EQ(parse_error(R"("\u12")"), "t.json:1:2: invalid \\u escape: expected 4 hex digits");
  EXPECT_EQ(parse_error(R"("\ud800")"), "t.json:1:2: unpaired surrogate \\ud800 in string");
  EXPECT_EQ(parse_error(R"("\ud800\u0041")"), "t.json:1:2: unpaired surrogate \\ud800 in string");
  EXPECT_EQ(parse_error(R"("x\udc00")"), "t.json:1:3: unpaired surrogate \\udc00 in string");
  EXPECT_EQ(parse_error(R"("\ud800\ud800")"), "t.json:1:2: unpaired surrogate \\ud800 in string");
}

TEST(JsonErrors, InvalidUtf8InStrings) {
  const char* bad[] = {
      "\"\x80\"",              // lone continuation byte
      "\"\xC0\xAF\"",          // overlong '/'
      "\"\xC3\"",              // truncated
      "\"\xE0\x80\xAF\"",      // overlong 3-byte
      "\"\xED\xA0\x80\"",      // UTF-8-encoded surrogate U+D800
      "\"\xF4\x90\x80\x80\"",  // above U+10FFFF
      "\"\xF5\x80\x80\x80\"",  // invalid lead byte
      "\"\xFF\"",
  };
  for (const char* text : bad) {
    EXPECT_EQ(parse_error(text), "t.json:1:2: invalid UTF-8 in string") << text;
  }
}

TEST(JsonErrors, DuplicateKeys) {
  EXPECT_EQ(parse_error("{\"x\": 1,\n \"x\": 2}"), "t.json:2:2: duplicate key \"x\"");
  EXPECT_EQ(parse_error(R"({"a": {"b": 1, "b": 1}})"), "t.json:1:16: duplicate key \"b\"");
  // The same key in different objects is fine.
  EXPECT_EQ(json::parse(R"({"a": {"a": 1}, "b": {"a": 2}})").at("b").at("a").as_int(), 2);
  // Escapes are decoded before comparing.
  EXPECT_EQ(parse_error(R"({"a": 1, "\u0061": 2})"), "t.json:1:10: duplicate key \"a\"");
}

TEST(JsonErrors, DepthLimitThrowsInsteadOfOverflowingTheStack) {
  const std::string deep(100000, '[');
  EXPECT_EQ(parse_error(deep), "t.json:1:65: nesting deeper than 64 levels");
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"a\":";
  EXPECT_EQ(parse_error(objects), "t.json:1:321: nesting deeper than 64 levels");

  // Exactly at the limit is fine.
  const std::string ok = std::string(64, '[') + std::string(64, ']');
  EXPECT_EQ(json::dump(json::parse(ok), -1), ok);
  const std::string too_deep = std::string(65, '[') + std::string(65, ']');
  EXPECT_EQ(parse_error(too_deep), "t.json:1:65: nesting deeper than 64 levels");

  json::ParseOptions options;
  options.max_depth = 2;
  EXPECT_EQ(json::parse("[[1]]", "t", options).size(), 1u);
  EXPECT_EQ(parse_error("[[[1]]]", "t.json", options), "t.json:1:3: nesting deeper than 2 levels");
  options.max_depth = 0;
  EXPECT_EQ(json::parse("7", "t", options).as_int(), 7);
  EXPECT_EQ(parse_error("[]", "t.json", options), "t.json:1:1: nesting deeper than 0 levels");
}

TEST(JsonErrors, SizeLimit) {
  json::ParseOptions options;
  options.max_size = 8;
  EXPECT_EQ(json::parse("[1,2,3]", "t", options).size(), 3u);
  EXPECT_EQ(parse_error("[1,2,3,4]", "t.json", options), "t.json:1:1: document too large (9 bytes, limit 8)");
}

// ---- typed accessors --------------------------------------------------------------------------------

TEST(JsonAccessors, TypeMismatchMessages) {
  const Value v = json::parse(R"({"s": "x", "n": 2.5, "b": true, "z": null, "a": [1], "o": {}})");
  EXPECT_EQ(error_of([&] { (void)v.at("s").as_number("params.cement_gap"); }),
            "params.cement_gap must be a number, not a string");
  EXPECT_EQ(error_of([&] { (void)v.at("n").as_string("name"); }), "name must be a string, not a number");
  EXPECT_EQ(error_of([&] { (void)v.at("z").as_bool("flag"); }), "flag must be a boolean, not null");
  EXPECT_EQ(error_of([&] { (void)v.at("b").as_array("edits"); }), "edits must be an array, not a boolean");
  EXPECT_EQ(error_of([&] { (void)v.at("a").as_object("params"); }), "params must be an object, not an array");
  EXPECT_EQ(error_of([&] { (void)v.at("o").as_number(); }), "value must be a number, not an object");
  EXPECT_EQ(error_of([&] { (void)v.at("s").as_int("count"); }), "count must be an integer, not a string");
}

TEST(JsonAccessors, AsIntRejectsFractionsAndOutOfRange) {
  EXPECT_EQ(Value(-7.0).as_int(), -7);
  EXPECT_EQ(Value(2147483647.0).as_int(), 2147483647);
  EXPECT_EQ(Value(-2147483648.0).as_int(), std::numeric_limits<int>::min());
  EXPECT_EQ(error_of([] { (void)Value(2.5).as_int("steps"); }), "steps must be an integer, not 2.5");
  EXPECT_EQ(error_of([] { (void)Value(2147483648.0).as_int("steps"); }),
            "steps must be an integer in [-2147483648, 2147483647], not 2147483648");
  EXPECT_EQ(error_of([] { (void)Value(1e300).as_int("steps"); }),
            "steps must be an integer in [-2147483648, 2147483647], not 1e+300");
  EXPECT_EQ(error_of([] { (void)Value(std::nan("")).as_int("steps"); }), "steps must be an integer, not NaN");
}

TEST(JsonAccessors, AsNumberRejectsNonFinite) {
  EXPECT_EQ(error_of([] { (void)Value(std::numeric_limits<double>::infinity()).as_number("gap"); }),
            "gap must be a finite number, not Infinity");
}

TEST(JsonAccessors, AsVec3) {
  EXPECT_EQ(json::parse("[1, -2.5, 3e2]").as_vec3(), Vec3(1, -2.5, 300));
  EXPECT_EQ(error_of([] { (void)json::parse("[1, 2]").as_vec3("landmarks.mesial"); }),
            "landmarks.mesial must be [x, y, z], not an array of 2 elements");
  EXPECT_EQ(error_of([] { (void)json::parse("[1, 2, 3, 4]").as_vec3("p"); }),
            "p must be [x, y, z], not an array of 4 elements");
  EXPECT_EQ(error_of([] { (void)json::parse("{}").as_vec3("p"); }), "p must be [x, y, z], not an object");
  EXPECT_EQ(error_of([] { (void)json::parse("[1, \"2\", 3]").as_vec3("p"); }),
            "p must be [x, y, z] of finite numbers, but element 1 is a string");
  Value nonfinite = Value::array();
  nonfinite.push_back(1.0);
  nonfinite.push_back(std::numeric_limits<double>::quiet_NaN());
  nonfinite.push_back(1.0);
  EXPECT_EQ(error_of([&] { (void)nonfinite.as_vec3("p"); }),
            "p must be [x, y, z] of finite numbers, but element 1 is NaN");
}

TEST(JsonAccessors, FindAtAndInsert) {
  Value v = json::parse(R"({"a": 1, "b": {"c": [1, 2]}})");
  ASSERT_NE(v.find("a"), nullptr);
  EXPECT_EQ(v.find("a")->as_int(), 1);
  EXPECT_EQ(v.find("zz"), nullptr);
  EXPECT_EQ(v.at("a").find("a"), nullptr);  // not an object
  EXPECT_EQ(Value().find("a"), nullptr);
  EXPECT_EQ(error_of([&] { (void)v.at("b").at("d", "params"); }), "params: missing \"d\"");
  EXPECT_EQ(error_of([&] { (void)v.at("zz"); }), "object: missing \"zz\"");
  EXPECT_EQ(error_of([&] { (void)v.at("a").at("x", "params.a"); }), "params.a must be an object, not a number");

  v["new"] = "x";
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(v.as_object().back().first, "new");
  v["a"] = 5;  // existing member is replaced, not duplicated
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(v.at("a").as_int(), 5);
  EXPECT_TRUE(v["missing"].is_null());
  EXPECT_EQ(v.size(), 4u);

  Value n;
  n["k"]["j"] = true;  // null turns into nested objects
  EXPECT_EQ(json::dump(n, -1), R"({"k":{"j":true}})");
  Value arr;
  arr.push_back(1);
  arr.push_back("two");
  EXPECT_EQ(json::dump(arr, -1), R"([1,"two"])");
  EXPECT_EQ(Value(3).size(), 0u);
  EXPECT_THROW(Value(3)["k"], InputError);
  EXPECT_THROW(Value("s").push_back(1), InputError);
}

TEST(JsonAccessors, Equality) {
  EXPECT_EQ(json::parse(R"({"a": 1, "b": [1, 2]})"), json::parse(R"({"b": [1, 2], "a": 1})"));
  EXPECT_NE(json::parse(R"({"a": 1})"), json::parse(R"({"a": 2})"));
  EXPECT_NE(json::parse(R"({"a": 1})"), json::parse(R"({"b": 1})"));
  EXPECT_NE(json::parse("[1, 2]"), json::parse("[2, 1]"));
  EXPECT_NE(json::parse("1"), json::parse("\"1\""));
  EXPECT_NE(json::parse("null"), json::parse("false"));
  EXPECT_EQ(Value(0.0), Value(-0.0));
}
