/// @file json.cpp
/// Strict RFC 8259 JSON reader and writer (see include/crownlink/core/json.h).
///
/// The parser is iterative (an explicit stack of open containers), so a hostile "[[[[..." document can
/// only hit the depth limit, never the machine stack. Errors are reported as
/// "<source>:<line>:<col>: <what>", line and column 1-based, the column counted in UTF-8 code points.
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <unordered_set>

namespace crownlink::json {

/// Private access for the parser (declared a friend of Value).
struct ValueAccess {
  static Value::Array& array(Value& v) { return v.array_; }
  static Value::Object& object(Value& v) { return v.object_; }
  static const Value::Array& array(const Value& v) { return v.array_; }
  static const Value::Object& object(const Value& v) { return v.object_; }
  static bool boolean(const Value& v) { return v.bool_; }
  static double number(const Value& v) { return v.number_; }
  static const std::string& string(const Value& v) { return v.string_; }
};

namespace {

// ---- helpers shared by the reader, the writer and the accessors -------------------------------------

const char* type_with_article(Value::Type t) {
  switch (t) {
    case Value::Type::Null:
      return "null";
    case Value::Type::Bool:
      return "a boolean";
    case Value::Type::Number:
      return "a number";
    case Value::Type::String:
      return "a string";
    case Value::Type::Array:
      return "an array";
    case Value::Type::Object:
      return "an object";
  }
  return "an unknown value";
}

/// Length of the valid UTF-8 sequence starting at s[i] (1..4), or 0 when it is not valid UTF-8
/// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF).
std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) -> unsigned { return static_cast<unsigned char>(s[k]); };
  const unsigned c = byte(i);
  if (c < 0x80) return 1;
  const std::size_t left = s.size() - i;
  const auto cont = [&](std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) {
    return byte(i + k) >= lo && byte(i + k) <= hi;
  };
  if (c >= 0xC2 && c <= 0xDF) return left >= 2 && cont(1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (left < 3) return 0;
    const unsigned lo = c == 0xE0 ? 0xA0 : 0x80;
    const unsigned hi = c == 0xED ? 0x9F : 0xBF;
    return cont(1, lo, hi) && cont(2) ? 3 : 0;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (left < 4) return 0;
    const unsigned lo = c == 0xF0 ? 0x90 : 0x80;
    const unsigned hi = c == 0xF4 ? 0x8F : 0xBF;
    return cont(1, lo, hi) && cont(2) && cont(3) ? 4 : 0;
  }
  return 0;
}

void append_hex4(std::string& out, unsigned v) {
  static const char* digits = "0123456789abcdef";
  out += "\\u";
  for (int shift = 12; shift >= 0; shift -= 4) out += digits[(v >> shift) & 0xF];
}

/// Appends `s` as a quoted JSON string. Invalid UTF-8 bytes (only possible in strings built in code;
/// parsed strings are validated) are written as \ufffd so the output is always valid JSON.
void append_quoted(std::string& out, std::string_view s) {
  out += '"';
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      const std::size_t n = utf8_sequence_length(s, i);
      if (n == 0) {
        out += "\\ufffd";
        ++i;
      } else {
        out.append(s.substr(i, n));
        i += n;
      }
      continue;
    }
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          append_hex4(out, c);
        } else {
          out += static_cast<char>(c);
        }
    }
    ++i;
  }
  out += '"';
}

/// Appends a number: integers up to 2^53 without a decimal point, other finite doubles in the shortest
/// form that reads back to the same double, non-finite values as null.
void append_number(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  char buf[64];
  if (d == 0.0) {
    out += std::signbit(d) ? "-0" : "0";
    return;
  }
  constexpr double kExactInt = 9007199254740992.0;  // 2^53
  if (std::trunc(d) == d && std::fabs(d) <= kExactInt) {
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(d));
    out.append(buf, r.ptr);
    return;
  }
  const auto r = std::to_chars(buf, buf + sizeof buf, d);  // shortest round-trip form
  out.append(buf, r.ptr);
}

std::string number_text(double d) {
  std::string s;
  append_number(s, d);
  if (!std::isfinite(d)) s = std::isnan(d) ? "NaN" : (d > 0 ? "Infinity" : "-Infinity");
  return s;
}

std::string quote_for_message(std::string_view s, std::size_t max_len = 80) {
  std::string out;
  if (s.size() > max_len) {
    // Cut at a code point boundary.
    std::size_t cut = max_len;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
    append_quoted(out, s.substr(0, cut));
    out.insert(out.size() - 1, "...");
  } else {
    append_quoted(out, s);
  }
  return out;
}

[[noreturn]] void type_error(std::string_view what, const char* expected, Value::Type actual) {
  throw InputError(std::string(what) + " must be " + expected + ", not " + type_with_article(actual));
}

// ---- the parser ---------------------------------------------------------------------------------

class Parser {
 public:
  Parser(std::string_view text, std::string_view source, const ParseOptions& options)
      : text_(text), source_(source), options_(options) {}

  Value run() {
    if (text_.size() > options_.max_size) {
      fail(0, "document too large (" + std::to_string(text_.size()) + " bytes, limit " +
                  std::to_string(options_.max_size) + ")");
    }
    // RFC 8259 section 8.1: a parser may ignore a leading byte order mark.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;

    Value root;
    bool want_value = true;
    for (;;) {
      if (want_value) {
        skip_ws();
        if (at_end()) fail(pos_, "unexpected end of input, expected a value");
        const char c = text_[pos_];
        if (c == '[' || c == '{') {
          if (stack_.size() >= options_.max_depth) {
            fail(pos_, "nesting deeper than " + std::to_string(options_.max_depth) + " levels");
          }
          Value* slot = attach(root, c == '[' ? Value::array() : Value::object());
          stack_.push_back(Frame{slot, c == '[', {}, {}});
          ++pos_;
          skip_ws();
          if (!at_end() && text_[pos_] == (c == '[' ? ']' : '}')) {
            ++pos_;
            stack_.pop_back();
            want_value = false;
          } else if (c == '{') {
            read_key();
          }
          continue;
        }
        attach(root, read_scalar());
        want_value = false;
        continue;
      }

      // A value is complete: close containers or move on to the next element.
      if (stack_.empty()) {
        skip_ws();
        if (!at_end()) fail(pos_, "unexpected " + describe(pos_) + " after the document");
        return root;
      }
      skip_ws();
      Frame& frame = stack_.back();
      if (frame.is_array) {
        if (at_end()) fail(pos_, "unexpected end of input in array, expected ',' or ']'");
        if (text_[pos_] == ',') {
          ++pos_;
          want_value = true;
        } else if (text_[pos_] == ']') {
          ++pos_;
          stack_.pop_back();
        } else {
          fail(pos_, "expected ',' or ']' in array");
        }
      } else {
        if (at_end()) fail(pos_, "unexpected end of input in object, expected ',' or '}'");
        if (text_[pos_] == ',') {
          ++pos_;
          read_key();
          want_value = true;
        } else if (text_[pos_] == '}') {
          ++pos_;
          stack_.pop_back();
        } else {
          fail(pos_, "expected ',' or '}' in object");
        }
      }
    }
  }

 private:
  struct Frame {
    Value* value;  // the open container (stable: its parent is not resized)
    bool is_array;
    std::string pending_key;               // objects: key of the value being read
    std::unordered_set<std::string> keys;  // objects: filled once the object is large
  };
  static constexpr std::size_t kLinearKeyScan = 16;

  [[nodiscard]] bool at_end() const { return pos_ >= text_.size(); }

  void skip_ws() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
      ++pos_;
    }
  }

  /// Puts a finished (or freshly opened) value where it belongs and returns its stable address.
  Value* attach(Value& root, Value v) {
    if (stack_.empty()) {
      root = std::move(v);
      return &root;
    }
    Frame& frame = stack_.back();
    if (frame.is_array) {
      auto& arr = ValueAccess::array(*frame.value);
      arr.push_back(std::move(v));
      return &arr.back();
    }
    auto& obj = ValueAccess::object(*frame.value);
    obj.emplace_back(std::move(frame.pending_key), std::move(v));
    return &obj.back().second;
  }

  /// Reads `"key" :` inside an object and checks it for duplicates.
  void read_key() {
    skip_ws();
    if (at_end()) fail(pos_, "unexpected end of input in object, expected a string key");
    if (text_[pos_] != '"') fail(pos_, "expected a string key in object, found " + describe(pos_));
    const std::size_t key_pos = pos_;
    std::string key = read_string();
    Frame& frame = stack_.back();
    const auto& members = ValueAccess::object(*frame.value);
    bool duplicate = false;
    if (members.size() < kLinearKeyScan) {
      for (const auto& m : members) duplicate = duplicate || m.first == key;
    } else {
      if (frame.keys.empty()) {
        for (const auto& m : members) frame.keys.insert(m.first);
      }
      duplicate = !frame.keys.insert(key).second;
    }
    if (duplicate) fail(key_pos, "duplicate key " + quote_for_message(key));
    skip_ws();
    if (at_end()) fail(pos_, "unexpected end of input in object, expected ':'");
    if (text_[pos_] != ':') fail(pos_, "expected ':' after object key, found " + describe(pos_));
    ++pos_;
    frame.pending_key = std::move(key);
  }

  Value read_scalar() {
    const char c = text_[pos_];
    if (c == '"') return Value(read_string());
    if (c == '-' || (c >= '0' && c <= '9')) return Value(read_number());
    if (c == 't' && text_.substr(pos_, 4) == "true") {
      pos_ += 4;
      return Value(true);
    }
    if (c == 'f' && text_.substr(pos_, 5) == "false") {
      pos_ += 5;
      return Value(false);
    }
    if (c == 'n' && text_.substr(pos_, 4) == "null") {
      pos_ += 4;
      return Value();
    }
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
      std::size_t end = pos_;
      while (end < text_.size() && end - pos_ < 32 && std::isalnum(static_cast<unsigned char>(text_[end]))) {
        ++end;
      }
      fail(pos_, "invalid literal '" + std::string(text_.substr(pos_, end - pos_)) +
                     "', expected a value (true, false, null, a number, a string, an array or an object)");
    }
    fail(pos_, "unexpected " + describe(pos_) + ", expected a value");
  }

  [[nodiscard]] bool digit_at(std::size_t i) const { return i < text_.size() && text_[i] >= '0' && text_[i] <= '9'; }

  double read_number() {
    const std::size_t start = pos_;
    if (text_[pos_] == '-') ++pos_;
    if (!digit_at(pos_)) fail(pos_, "invalid number: expected a digit after '-'");
    if (text_[pos_] == '0') {
      ++pos_;
      if (digit_at(pos_)) fail(start, "invalid number: leading zeros are not allowed");
    } else {
      while (digit_at(pos_)) ++pos_;
    }
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      if (!digit_at(pos_)) fail(pos_, "invalid number: expected a digit after '.'");
      while (digit_at(pos_)) ++pos_;
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      if (!digit_at(pos_)) fail(pos_, "invalid number: expected a digit in the exponent");
      while (digit_at(pos_)) ++pos_;
    }
    const std::string_view num = text_.substr(start, pos_ - start);
    double d = 0.0;
    const auto r = std::from_chars(num.data(), num.data() + num.size(), d);
    if (r.ec == std::errc::result_out_of_range) {
      if (overflows(num)) fail(start, "number out of range");
      return num[0] == '-' ? -0.0 : 0.0;  // underflow: rounds to zero
    }
    if (r.ec != std::errc() || r.ptr != num.data() + num.size() || !std::isfinite(d)) {
      fail(start, "number out of range");
    }
    return d;
  }

  /// For a grammatical number that from_chars reported out of range: too large (true) or too small.
  static bool overflows(std::string_view num) {
    std::size_t i = num[0] == '-' ? 1 : 0;
    long long magnitude = 0;  // decimal exponent of the first significant digit
    bool found = false;
    long long int_digits = 0;
    for (; i < num.size() && num[i] >= '0' && num[i] <= '9'; ++i) {
      if (found) {
        ++int_digits;
      } else if (num[i] != '0') {
        found = true;
        int_digits = 1;
      }
    }
    if (found) magnitude = int_digits - 1;
    if (i < num.size() && num[i] == '.') {
      ++i;
      long long k = 0;
      for (; i < num.size() && num[i] >= '0' && num[i] <= '9'; ++i) {
        ++k;
        if (!found && num[i] != '0') {
          found = true;
          magnitude = -k;
        }
      }
    }
    long long exponent = 0;
    if (i < num.size() && (num[i] == 'e' || num[i] == 'E')) {
      ++i;
      bool negative = false;
      if (num[i] == '+' || num[i] == '-') negative = num[i++] == '-';
      for (; i < num.size(); ++i) {
        exponent = std::min<long long>(exponent * 10 + (num[i] - '0'), 1'000'000'000LL);
      }
      if (negative) exponent = -exponent;
    }
    return found && magnitude + exponent > 0;
  }

  unsigned read_hex4(std::size_t at) {
    if (at + 4 > text_.size()) fail(at - 2, "invalid \\u escape: expected 4 hex digits");
    unsigned v = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const char h = text_[at + k];
      v <<= 4;
      if (h >= '0' && h <= '9') {
        v |= static_cast<unsigned>(h - '0');
      } else if (h >= 'a' && h <= 'f') {
        v |= static_cast<unsigned>(h - 'a' + 10);
      } else if (h >= 'A' && h <= 'F') {
        v |= static_cast<unsigned>(h - 'A' + 10);
      } else {
        fail(at - 2, "invalid \\u escape: expected 4 hex digits");
      }
    }
    return v;
  }

  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  std::string read_string() {
    const std::size_t open = pos_;
    ++pos_;  // opening quote
    std::string out;
    for (;;) {
      // Copy a run of plain printable ASCII in one go.
      std::size_t run = pos_;
      while (run < text_.size()) {
        const unsigned char c = static_cast<unsigned char>(text_[run]);
        if (c == '"' || c == '\\' || c < 0x20 || c >= 0x80) break;
        ++run;
      }
      out.append(text_.substr(pos_, run - pos_));
      pos_ = run;
      if (at_end()) fail(open, "unterminated string");
      const unsigned char c = static_cast<unsigned char>(text_[pos_]);
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (c < 0x20) {
        fail(pos_, "control character " + describe(pos_) + " in string (must be escaped)");
      }
      if (c >= 0x80) {
        const std::size_t n = utf8_sequence_length(text_, pos_);
        if (n == 0) fail(pos_, "invalid UTF-8 in string");
        out.append(text_.substr(pos_, n));
        pos_ += n;
        continue;
      }
      // Backslash escape.
      const std::size_t esc = pos_;
      if (pos_ + 1 >= text_.size()) fail(open, "unterminated string");
      const char e = text_[pos_ + 1];
      pos_ += 2;
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = read_hex4(pos_);
          pos_ += 4;
          if (cp >= 0xDC00 && cp <= 0xDFFF) fail(esc, "unpaired surrogate " + escape_text(cp) + " in string");
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (text_.substr(pos_, 2) != "\\u") {
              fail(esc, "unpaired surrogate " + escape_text(cp) + " in string");
            }
            const unsigned low = read_hex4(pos_ + 2);
            if (low < 0xDC00 || low > 0xDFFF) {
              fail(esc, "unpaired surrogate " + escape_text(cp) + " in string");
            }
            pos_ += 6;
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          if (static_cast<unsigned char>(e) >= 0x20 && static_cast<unsigned char>(e) < 0x7F) {
            fail(esc, std::string("invalid escape '\\") + e + "' in string");
          }
          fail(esc, "invalid escape in string");
      }
    }
  }

  static std::string escape_text(unsigned cp) {
    std::string s;
    append_hex4(s, cp);
    return s;
  }

  /// "'x'" for printable ASCII, "byte 0xNN" otherwise, "end of input" at the end.
  [[nodiscard]] std::string describe(std::size_t at) const {
    if (at >= text_.size()) return "end of input";
    const unsigned char c = static_cast<unsigned char>(text_[at]);
    if (c >= 0x20 && c < 0x7F) return std::string("'") + static_cast<char>(c) + "'";
    static const char* digits = "0123456789ABCDEF";
    return std::string("byte 0x") + digits[c >> 4] + digits[c & 0xF];
  }

  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    at = std::min(at, text_.size());
    std::size_t line = 1;
    std::size_t line_start = 0;
    for (std::size_t i = 0; i < at; ++i) {
      if (text_[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    std::size_t col = 1;
    for (std::size_t i = line_start; i < at; ++i) {
      if ((static_cast<unsigned char>(text_[i]) & 0xC0) != 0x80) ++col;  // count code points
    }
    throw InputError(std::string(source_) + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what);
  }

  std::string_view text_;
  std::string_view source_;
  const ParseOptions& options_;
  std::size_t pos_ = 0;
  std::vector<Frame> stack_;
};

// ---- the writer ---------------------------------------------------------------------------------

void newline(std::string& out, int indent, int level) {
  if (indent < 0) return;
  out += '\n';
  out.append(static_cast<std::size_t>(indent) * static_cast<std::size_t>(level), ' ');
}

void write(std::string& out, const Value& v, int indent, int level) {
  switch (v.type()) {
    case Value::Type::Null:
      out += "null";
      return;
    case Value::Type::Bool:
      out += ValueAccess::boolean(v) ? "true" : "false";
      return;
    case Value::Type::Number:
      append_number(out, ValueAccess::number(v));
      return;
    case Value::Type::String:
      append_quoted(out, ValueAccess::string(v));
      return;
    case Value::Type::Array: {
      const auto& arr = ValueAccess::array(v);
      if (arr.empty()) {
        out += "[]";
        return;
      }
      out += '[';
      for (std::size_t i = 0; i < arr.size(); ++i) {
        if (i > 0) out += ',';
        newline(out, indent, level + 1);
        write(out, arr[i], indent, level + 1);
      }
      newline(out, indent, level);
      out += ']';
      return;
    }
    case Value::Type::Object: {
      const auto& obj = ValueAccess::object(v);
      if (obj.empty()) {
        out += "{}";
        return;
      }
      out += '{';
      for (std::size_t i = 0; i < obj.size(); ++i) {
        if (i > 0) out += ',';
        newline(out, indent, level + 1);
        append_quoted(out, obj[i].first);
        out += indent < 0 ? ":" : ": ";
        write(out, obj[i].second, indent, level + 1);
      }
      newline(out, indent, level);
      out += '}';
      return;
    }
  }
}

}  // namespace

// ---- Value ----------------------------------------------------------------------------------------

Value::Value(const Vec3& v) : type_(Type::Array), array_{Value(v.x()), Value(v.y()), Value(v.z())} {}

Value Value::object() {
  Value v;
  v.type_ = Type::Object;
  return v;
}

bool Value::as_bool(std::string_view what) const {
  if (type_ != Type::Bool) type_error(what, "a boolean", type_);
  return bool_;
}

double Value::as_number(std::string_view what) const {
  if (type_ != Type::Number) type_error(what, "a number", type_);
  if (!std::isfinite(number_)) {
    throw InputError(std::string(what) + " must be a finite number, not " + number_text(number_));
  }
  return number_;
}

int Value::as_int(std::string_view what) const {
  if (type_ != Type::Number) type_error(what, "an integer", type_);
  if (!std::isfinite(number_) || std::trunc(number_) != number_) {
    throw InputError(std::string(what) + " must be an integer, not " + number_text(number_));
  }
  if (number_ < static_cast<double>(std::numeric_limits<int>::min()) ||
      number_ > static_cast<double>(std::numeric_limits<int>::max())) {
    throw InputError(std::string(what) + " must be an integer in [" + std::to_string(std::numeric_limits<int>::min()) +
                     ", " + std::to_string(std::numeric_limits<int>::max()) + "], not " + number_text(number_));
  }
  return static_cast<int>(number_);
}

const std::string& Value::as_string(std::string_view what) const {
  if (type_ != Type::String) type_error(what, "a string", type_);
  return string_;
}

const Value::Array& Value::as_array(std::string_view what) const {
  if (type_ != Type::Array) type_error(what, "an array", type_);
  return array_;
}

Value::Array& Value::as_array(std::string_view what) {
  if (type_ != Type::Array) type_error(what, "an array", type_);
  return array_;
}

const Value::Object& Value::as_object(std::string_view what) const {
  if (type_ != Type::Object) type_error(what, "an object", type_);
  return object_;
}

Value::Object& Value::as_object(std::string_view what) {
  if (type_ != Type::Object) type_error(what, "an object", type_);
  return object_;
}

Vec3 Value::as_vec3(std::string_view what) const {
  const auto bad = [&]() -> InputError {
    return InputError(std::string(what) + " must be [x, y, z], not " +
                      (type_ == Type::Array ? "an array of " + std::to_string(array_.size()) +
                                                  (array_.size() == 1 ? " element" : " elements")
                                            : std::string(type_with_article(type_))));
  };
  if (type_ != Type::Array || array_.size() != 3) throw bad();
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    const Value& e = array_[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.number_)) {
      throw InputError(std::string(what) + " must be [x, y, z] of finite numbers, but element " + std::to_string(i) +
                       " is " + (e.is_number() ? number_text(e.number_) : std::string(type_with_article(e.type_))));
    }
    out[i] = e.number_;
  }
  return out;
}

const Value* Value::find(std::string_view key) const {
  if (type_ != Type::Object) return nullptr;
  for (const auto& m : object_) {
    if (m.first == key) return &m.second;
  }
  return nullptr;
}

const Value& Value::at(std::string_view key, std::string_view what) const {
  if (type_ != Type::Object) type_error(what, "an object", type_);
  const Value* v = find(key);
  if (v == nullptr) throw InputError(std::string(what) + ": missing " + quote_for_message(key));
  return *v;
}

Value& Value::operator[](std::string_view key) {
  if (type_ == Type::Null) type_ = Type::Object;
  if (type_ != Type::Object) {
    throw InputError(std::string("cannot look up ") + quote_for_message(key) + " in " + type_with_article(type_) +
                     ", only in an object");
  }
  for (auto& m : object_) {
    if (m.first == key) return m.second;
  }
  object_.emplace_back(std::string(key), Value());
  return object_.back().second;
}

void Value::push_back(Value v) {
  if (type_ == Type::Null) type_ = Type::Array;
  if (type_ != Type::Array) {
    throw InputError(std::string("cannot append to ") + type_with_article(type_) + ", only to an array");
  }
  array_.push_back(std::move(v));
}

std::size_t Value::size() const {
  if (type_ == Type::Array) return array_.size();
  if (type_ == Type::Object) return object_.size();
  return 0;
}

bool operator==(const Value& a, const Value& b) {
  if (a.type_ != b.type_) return false;
  switch (a.type_) {
    case Value::Type::Null:
      return true;
    case Value::Type::Bool:
      return a.bool_ == b.bool_;
    case Value::Type::Number:
      return a.number_ == b.number_;
    case Value::Type::String:
      return a.string_ == b.string_;
    case Value::Type::Array:
      return a.array_ == b.array_;
    case Value::Type::Object: {
      if (a.object_.size() != b.object_.size()) return false;
      for (std::size_t i = 0; i < a.object_.size(); ++i) {
        const auto& [key, value] = a.object_[i];
        // Fast path: same order.
        if (b.object_[i].first == key) {
          if (!(b.object_[i].second == value)) return false;
          continue;
        }
        const Value* other = b.find(key);
        if (other == nullptr || !(*other == value)) return false;
      }
      return true;
    }
  }
  return false;
}

// ---- free functions -------------------------------------------------------------------------------

Value parse(std::string_view text, std::string_view source, const ParseOptions& options) {
  return Parser(text, source, options).run();
}

Value parse_file(const std::string& path, const ParseOptions& options) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > options.max_size) {
    throw InputError(path + ":1:1: document too large (" + std::to_string(bytes) + " bytes, limit " +
                     std::to_string(options.max_size) + ")");
  }
  const std::string text = read_file(path);
  return parse(text, path, options);
}

std::string dump(const Value& v, int indent) {
  std::string out;
  write(out, v, indent, 0);
  return out;
}

}  // namespace crownlink::json
