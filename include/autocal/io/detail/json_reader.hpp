/// \file json_reader.hpp
/// A small, strict JSON reader (RFC 8259) for autocal's own small files (saved calibrations):
/// the whole text becomes a tree of `json_value`s, each with its 1-based line and column, so
/// that the code reading the tree can name the position of a value it does not accept.
///
/// Strict: exactly one value (whitespace around it only); no comments, no trailing commas, no
/// single quotes; numbers as the grammar -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)? only,
/// converted by std::from_chars (correctly rounded), out-of-range numbers (1e999) rejected;
/// NaN and infinities are not JSON and are rejected by name; strings must be valid UTF-8 with no
/// raw control character, escapes \" \\ \/ \b \f \n \r \t \uXXXX (surrogate pairs combined,
/// lone surrogates rejected); duplicate keys in an object rejected (which one would count?);
/// nesting deeper than `max_depth` rejected (no unbounded recursion). A UTF-8 byte order mark
/// at the start is skipped; columns count bytes from the start of the line, after the mark on
/// line 1 (io/error.hpp). Every error is an io_error `file:line:column: message`.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "autocal/io/error.hpp"

namespace autocal::io::detail {

enum class json_type { null, boolean, number, string, array, object };

[[nodiscard]] constexpr const char* name(json_type t) {
  switch (t) {
    case json_type::null: return "null";
    case json_type::boolean: return "a boolean";
    case json_type::number: return "a number";
    case json_type::string: return "a string";
    case json_type::array: return "an array";
    case json_type::object: return "an object";
  }
  return "null";
}

/// One parsed value and where it starts.
struct json_value {
  json_type type = json_type::null;
  bool boolean = false;
  /// The number's value (type number).
  double number = 0;
  /// True when the number's literal has neither fraction nor exponent (an integer literal).
  bool integer_literal = false;
  /// A string's contents (UTF-8, escapes resolved), or a number's literal as written.
  std::string text;
  /// Array elements; object member values (in file order) with `keys` beside them.
  std::vector<json_value> items;
  std::vector<std::string> keys;
  /// 1-based position of the value's first character.
  std::size_t line = 0, column = 0;

  [[nodiscard]] bool is(json_type t) const { return type == t; }
  /// The member named `key` of an object, or nullptr.
  [[nodiscard]] const json_value* find(std::string_view key) const {
    if (type != json_type::object) return nullptr;
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return &items[i];
    return nullptr;
  }
};

/// The recursive-descent parser behind `parse_json`.
class json_parser {
 public:
  static constexpr int max_depth = 64;

  json_parser(std::string_view text, std::string file) : s_(text), file_(std::move(file)) {
    if (s_.size() >= 3 && s_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = line_start_ = 3;
  }

  json_value parse() {
    skip_whitespace();
    if (pos_ >= s_.size()) fail_here("empty file: expected a JSON value");
    json_value v = value(0);
    skip_whitespace();
    if (pos_ < s_.size()) fail_here("unexpected content after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail_at(std::size_t line, std::size_t column, const std::string& message) const {
    throw io_error(file_, line, column, message);
  }
  [[noreturn]] void fail_here(const std::string& message) const { fail_at(line_, column(), message); }
  [[nodiscard]] std::size_t column() const { return pos_ - line_start_ + 1; }
  [[nodiscard]] bool at_end() const { return pos_ >= s_.size(); }
  [[nodiscard]] char peek() const { return s_[pos_]; }

  void skip_whitespace() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '\n') {
        ++pos_;
        ++line_;
        line_start_ = pos_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++pos_;
      } else {
        return;
      }
    }
  }

  static std::string describe(char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
    char buf[8];
    static const char* digits = "0123456789abcdef";
    buf[0] = '0';
    buf[1] = 'x';
    buf[2] = digits[u >> 4];
    buf[3] = digits[u & 15];
    buf[4] = 0;
    return std::string("byte ") + buf;
  }

  json_value value(int depth) {
    if (depth > max_depth) fail_here("nesting deeper than " + std::to_string(max_depth) + " levels");
    if (at_end()) fail_here("unexpected end of file: expected a value");
    json_value v;
    v.line = line_;
    v.column = column();
    const char c = peek();
    if (c == '{') {
      object(v, depth);
    } else if (c == '[') {
      array(v, depth);
    } else if (c == '"') {
      v.type = json_type::string;
      v.text = string_literal();
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      number(v);
    } else if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
      word(v);
    } else {
      fail_here("unexpected " + describe(c) + ": expected a value");
    }
    return v;
  }

  void object(json_value& v, int depth) {
    v.type = json_type::object;
    ++pos_;  // '{'
    skip_whitespace();
    if (!at_end() && peek() == '}') {
      ++pos_;
      return;
    }
    for (;;) {
      skip_whitespace();
      if (at_end()) fail_here("unexpected end of file: expected a key (the object is not closed)");
      if (peek() != '"') fail_here("unexpected " + describe(peek()) + ": expected a key in double quotes");
      const std::size_t key_line = line_, key_column = column();
      std::string key = string_literal();
      for (const std::string& k : v.keys)
        if (k == key) fail_at(key_line, key_column, "duplicate key \"" + key + "\"");
      skip_whitespace();
      if (at_end()) fail_here("unexpected end of file: expected ':'");
      if (peek() != ':') fail_here("unexpected " + describe(peek()) + ": expected ':' after the key");
      ++pos_;
      skip_whitespace();
      v.keys.push_back(std::move(key));
      v.items.push_back(value(depth + 1));
      skip_whitespace();
      if (at_end()) fail_here("unexpected end of file: expected ',' or '}' (the object is not closed)");
      if (peek() == ',') {
        ++pos_;
        skip_whitespace();
        if (!at_end() && peek() == '}') fail_here("trailing comma before '}'");
        continue;
      }
      if (peek() == '}') {
        ++pos_;
        return;
      }
      fail_here("unexpected " + describe(peek()) + ": expected ',' or '}'");
    }
  }

  void array(json_value& v, int depth) {
    v.type = json_type::array;
    ++pos_;  // '['
    skip_whitespace();
    if (!at_end() && peek() == ']') {
      ++pos_;
      return;
    }
    for (;;) {
      skip_whitespace();
      v.items.push_back(value(depth + 1));
      skip_whitespace();
      if (at_end()) fail_here("unexpected end of file: expected ',' or ']' (the array is not closed)");
      if (peek() == ',') {
        ++pos_;
        skip_whitespace();
        if (!at_end() && peek() == ']') fail_here("trailing comma before ']'");
        continue;
      }
      if (peek() == ']') {
        ++pos_;
        return;
      }
      fail_here("unexpected " + describe(peek()) + ": expected ',' or ']'");
    }
  }

  void word(json_value& v) {
    const std::size_t start = pos_;
    while (!at_end() && ((peek() >= 'a' && peek() <= 'z') || (peek() >= 'A' && peek() <= 'Z'))) ++pos_;
    const std::string_view w = s_.substr(start, pos_ - start);
    if (w == "true" || w == "false") {
      v.type = json_type::boolean;
      v.boolean = w == "true";
      return;
    }
    if (w == "null") {
      v.type = json_type::null;
      return;
    }
    pos_ = start;
    if (w == "NaN" || w == "nan" || w == "Infinity" || w == "inf" || w == "infinity")
      fail_here("'" + std::string(w) + "' is not a JSON number (NaN and infinities cannot be stored)");
    fail_here("unexpected word '" + std::string(w) + "': expected a value");
  }

  void number(json_value& v) {
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t from = pos_;
      while (!at_end() && peek() >= '0' && peek() <= '9') ++pos_;
      return pos_ - from;
    };
    bool integer = true;
    if (peek() == '-') {
      ++pos_;
      if (!at_end() && (peek() == 'I' || peek() == 'i' || peek() == 'N' || peek() == 'n'))
        fail_at(v.line, v.column, "'-" + std::string(1, peek()) +
                                      "...' is not a JSON number (NaN and infinities cannot be stored)");
    }
    if (at_end() || !(peek() >= '0' && peek() <= '9')) fail_here("malformed number: expected a digit");
    if (peek() == '0') {
      ++pos_;
      if (!at_end() && peek() >= '0' && peek() <= '9') fail_here("malformed number: leading zero");
    } else {
      digits();
    }
    if (!at_end() && peek() == '.') {
      integer = false;
      ++pos_;
      if (digits() == 0) fail_here("malformed number: expected a digit after '.'");
    }
    if (!at_end() && (peek() == 'e' || peek() == 'E')) {
      integer = false;
      ++pos_;
      if (!at_end() && (peek() == '+' || peek() == '-')) ++pos_;
      if (digits() == 0) fail_here("malformed number: expected a digit in the exponent");
    }
    if (!at_end() && ((peek() >= 'a' && peek() <= 'z') || (peek() >= 'A' && peek() <= 'Z') || peek() == '.'))
      fail_here("malformed number: unexpected " + describe(peek()));
    const std::string_view literal = s_.substr(start, pos_ - start);
    double x = 0;
    const std::from_chars_result r = std::from_chars(literal.data(), literal.data() + literal.size(), x);
    if (r.ec == std::errc::result_out_of_range)
      fail_at(v.line, v.column, "number " + std::string(literal) + " is out of the range of a double");
    if (r.ec != std::errc() || r.ptr != literal.data() + literal.size())
      fail_at(v.line, v.column, "malformed number " + std::string(literal));
    v.type = json_type::number;
    v.number = x;
    v.integer_literal = integer;
    v.text = std::string(literal);
  }

  unsigned hex4() {
    unsigned u = 0;
    for (int i = 0; i < 4; ++i) {
      if (at_end()) fail_here("unexpected end of file in a \\u escape");
      const char c = peek();
      unsigned d;
      if (c >= '0' && c <= '9') d = static_cast<unsigned>(c - '0');
      else if (c >= 'a' && c <= 'f') d = static_cast<unsigned>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') d = static_cast<unsigned>(c - 'A' + 10);
      else fail_here("malformed \\u escape: expected a hexadecimal digit");
      u = u * 16 + d;
      ++pos_;
    }
    return u;
  }

  static void append_utf8(std::string& out, std::uint32_t cp) {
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

  /// Copies one UTF-8 encoded character (its first byte at pos_, >= 0x80), checking it.
  void utf8_character(std::string& out) {
    const unsigned char b0 = static_cast<unsigned char>(peek());
    int n = 0;
    std::uint32_t cp = 0, min = 0;
    if (b0 >= 0xC2 && b0 <= 0xDF) {
      n = 1;
      cp = b0 & 0x1F;
      min = 0x80;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
      n = 2;
      cp = b0 & 0x0F;
      min = 0x800;
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
      n = 3;
      cp = b0 & 0x07;
      min = 0x10000;
    } else {
      fail_here("invalid UTF-8 in a string (" + describe(static_cast<char>(b0)) + ")");
    }
    if (pos_ + static_cast<std::size_t>(n) >= s_.size())
      fail_here("invalid UTF-8 in a string (truncated sequence)");
    for (int i = 1; i <= n; ++i) {
      const unsigned char b = static_cast<unsigned char>(s_[pos_ + static_cast<std::size_t>(i)]);
      if ((b & 0xC0) != 0x80) fail_here("invalid UTF-8 in a string (bad continuation byte)");
      cp = (cp << 6) | (b & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      fail_here("invalid UTF-8 in a string (overlong, surrogate or out of range)");
    out.append(s_.data() + pos_, static_cast<std::size_t>(n) + 1);
    pos_ += static_cast<std::size_t>(n) + 1;
  }

  std::string string_literal() {
    const std::size_t open_line = line_, open_column = column();
    ++pos_;  // '"'
    std::string out;
    for (;;) {
      if (at_end())
        fail_at(open_line, open_column, "unterminated string (end of file before the closing '\"')");
      const char c = peek();
      const unsigned char u = static_cast<unsigned char>(c);
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (c == '\n') fail_at(open_line, open_column, "unterminated string (end of line before the closing '\"')");
      if (u < 0x20) fail_here("raw control character " + describe(c) + " in a string (escape it)");
      if (u >= 0x80) {
        utf8_character(out);
        continue;
      }
      if (c != '\\') {
        out += c;
        ++pos_;
        continue;
      }
      const std::size_t escape_column = column();
      ++pos_;
      if (at_end()) fail_here("unexpected end of file in an escape");
      const char e = peek();
      ++pos_;
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          std::uint32_t cp = hex4();
          if (cp >= 0xDC00 && cp <= 0xDFFF) fail_at(line_, escape_column, "lone low surrogate in a \\u escape");
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (pos_ + 1 >= s_.size() || s_[pos_] != '\\' || s_[pos_ + 1] != 'u')
              fail_at(line_, escape_column, "high surrogate not followed by a \\u low surrogate");
            pos_ += 2;
            const std::uint32_t low = hex4();
            if (low < 0xDC00 || low > 0xDFFF)
              fail_at(line_, escape_column, "high surrogate not followed by a low surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          fail_at(line_, escape_column, "unknown escape '\\" + std::string(1, e) + "'");
      }
    }
  }

  std::string_view s_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t line_start_ = 0;
};

/// Parses one JSON text; errors are io_errors naming `file`, line and column.
[[nodiscard]] inline json_value parse_json(std::string_view text, std::string file) {
  return json_parser(text, std::move(file)).parse();
}

}  // namespace autocal::io::detail
