#pragma once
/// @file json.h
/// A small, strict JSON reader and writer for CrownLink's files (landmarks, edits, params, sessions,
/// reports). The parser never trusts its input: depth, size and number limits, and every error says
/// "<source>:<line>:<col>: <what>" in an InputError. Objects keep insertion order.
#include <crownlink/mesh/tri_mesh.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace crownlink::json {

/// One JSON value. Numbers are doubles (integers are exact up to 2^53).
class Value {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };
  using Array = std::vector<Value>;
  using Object = std::vector<std::pair<std::string, Value>>;

  Value() = default;        ///< null
  Value(std::nullptr_t) {}  ///< null
  Value(bool b) : type_(Type::Bool), bool_(b) {}
  Value(double d) : type_(Type::Number), number_(d) {}
  Value(int i) : type_(Type::Number), number_(i) {}
  Value(long i) : type_(Type::Number), number_(static_cast<double>(i)) {}
  Value(long long i) : type_(Type::Number), number_(static_cast<double>(i)) {}
  Value(unsigned long i) : type_(Type::Number), number_(static_cast<double>(i)) {}
  Value(unsigned long long i) : type_(Type::Number), number_(static_cast<double>(i)) {}
  Value(const char* s) : type_(Type::String), string_(s) {}
  Value(std::string s) : type_(Type::String), string_(std::move(s)) {}
  Value(std::string_view s) : type_(Type::String), string_(s) {}
  Value(Array a) : type_(Type::Array), array_(std::move(a)) {}
  Value(const Vec3& v);  ///< [x, y, z]

  static Value array() { return Value(Array{}); }
  static Value object();

  [[nodiscard]] Type type() const { return type_; }
  [[nodiscard]] bool is_null() const { return type_ == Type::Null; }
  [[nodiscard]] bool is_bool() const { return type_ == Type::Bool; }
  [[nodiscard]] bool is_number() const { return type_ == Type::Number; }
  [[nodiscard]] bool is_string() const { return type_ == Type::String; }
  [[nodiscard]] bool is_array() const { return type_ == Type::Array; }
  [[nodiscard]] bool is_object() const { return type_ == Type::Object; }

  /// Typed accessors; `what` names the value in the InputError thrown on a type mismatch
  /// (e.g. "edits[2].normal must be a number").
  [[nodiscard]] bool as_bool(std::string_view what = "value") const;
  [[nodiscard]] double as_number(std::string_view what = "value") const;  ///< finite
  [[nodiscard]] int as_int(std::string_view what = "value") const;        ///< integral, in int range
  [[nodiscard]] const std::string& as_string(std::string_view what = "value") const;
  [[nodiscard]] const Array& as_array(std::string_view what = "value") const;
  [[nodiscard]] Array& as_array(std::string_view what = "value");
  [[nodiscard]] const Object& as_object(std::string_view what = "value") const;
  [[nodiscard]] Vec3 as_vec3(std::string_view what = "value") const;  ///< array of 3 finite numbers

  /// Object member or nullptr (also nullptr when this is not an object).
  [[nodiscard]] const Value* find(std::string_view key) const;
  /// Object member; throws InputError "<what>: missing \"key\"" when absent.
  [[nodiscard]] const Value& at(std::string_view key, std::string_view what = "object") const;
  /// Object member, inserted as null when absent (turns a null value into an object).
  Value& operator[](std::string_view key);
  /// Appends to an array (turns a null value into an array).
  void push_back(Value v);
  /// Number of elements of an array or members of an object, else 0.
  [[nodiscard]] std::size_t size() const;
  /// Mutable object members; throws InputError "<what> must be an object, not ..." otherwise.
  [[nodiscard]] Object& as_object(std::string_view what = "value");

  /// Deep equality: same type and contents. Numbers compare with == (so 0.0 == -0.0, NaN != NaN);
  /// objects compare as unordered sets of members (insertion order is ignored).
  friend bool operator==(const Value& a, const Value& b);

 private:
  friend struct ValueAccess;  // the parser in json.cpp builds values in place

  Type type_ = Type::Null;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  Array array_;
  Object object_;
};

/// Limits that keep a hostile file from exhausting the stack or memory.
struct ParseOptions {
  std::size_t max_depth = 64;
  std::size_t max_size = 256u << 20;  ///< bytes
};

/// Parses one JSON document (trailing whitespace only). @throws InputError "<source>:<line>:<col>: ...".
/// Strict RFC 8259: no comments, trailing commas, NaN/Infinity, leading zeros, lone surrogates, invalid
/// UTF-8, raw control characters in strings or duplicate keys; a number too large for a double is an
/// error ("number out of range"), one too small rounds to zero. A leading UTF-8 byte order mark is
/// ignored. Line and column are 1-based; the column counts UTF-8 code points. The parser is iterative,
/// so nesting beyond options.max_depth is an error, never a stack overflow.
Value parse(std::string_view text, std::string_view source = "input", const ParseOptions& options = {});
/// Reads and parses a file. @throws InputError (missing file, malformed JSON) naming the path.
Value parse_file(const std::string& path, const ParseOptions& options = {});
/// Serializes; indent < 0 gives one line, indent >= 0 one member per line indented by `indent` spaces
/// per level (no trailing newline). Integers up to 2^53 print without a decimal point, other doubles in
/// the shortest form that reads back equal; non-finite numbers are written as null. Strings are escaped
/// (control characters as \u00XX); invalid UTF-8 bytes in strings built in code become \ufffd.
std::string dump(const Value& v, int indent = 2);

}  // namespace crownlink::json
