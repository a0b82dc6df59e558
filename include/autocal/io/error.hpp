/// \file error.hpp
/// Errors and warnings of the io layer.
///
/// - `io_error`: a fatal problem (unreadable file, malformed header, no usable row), with the
///   position in compiler style: `what()` is `file:line:column: message`.
/// - `diagnostics`: the sink of non-fatal problems. A rejected row is counted by reason (never
///   silently dropped); only the first few messages are kept, so memory stays bounded however
///   many rows go bad.
///
/// Positions: lines and columns are 1-based; a column counts bytes from the start of the line
/// (after a UTF-8 byte order mark on line 1), as compilers do. For .npy arrays a "line" is the
/// row of the array and a "column" its column, both 1-based. A position with line 0 means "the
/// file as a whole" and prints as `file: message`.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace autocal::io {

/// `file:line:column`, `file:line` (column 0) or `file` (line 0).
[[nodiscard]] inline std::string format_position(std::string_view file, std::size_t line,
                                                 std::size_t column) {
  std::string s(file);
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
    if (column > 0) {
      s += ':';
      s += std::to_string(column);
    }
  }
  return s;
}

/// A fatal input error, naming the file, line and column.
class io_error : public std::runtime_error {
 public:
  io_error(std::string file, std::size_t line, std::size_t column, std::string message)
      : std::runtime_error(format_position(file, line, column) + ": " + message),
        file_(std::move(file)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}

  /// The file the error is in, as given to the reader.
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// 1-based line (row for arrays); 0 when the error concerns the whole file.
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  /// 1-based byte column (array column); 0 when unknown.
  [[nodiscard]] std::size_t column() const noexcept { return column_; }
  /// The message without the position.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
  std::string message_;
};

/// What went wrong with one row. Rejections drop the row (and count in `rejected_rows`);
/// notices keep it.
enum class issue : unsigned char {
  // -- rejections: the row is dropped --
  bad_number,           ///< a field that should hold a number does not parse
  non_finite,           ///< NaN or infinity
  missing_value,        ///< a required field is empty
  out_of_range,         ///< a number outside its valid range (latitude 91 deg, an acceleration of
                        ///< 1e300 m/s^2, a time far ahead of the rows around it, ...)
  time_not_increasing,  ///< the time goes backwards or repeats
  wrong_field_count,    ///< not as many fields as the header names
  malformed_row,        ///< CSV syntax: unterminated quote, junk after a quote, too many fields
  line_too_long,        ///< a line longer than the reader's bound
  // -- notices: the row is kept --
  attitude_dropped,        ///< quaternion partly present or not unit length: attitude removed
  optional_value_dropped,  ///< an optional value (gyro triple, speed, accuracy) removed
  time_gap,                ///< a long gap between consecutive samples
  note,                    ///< any other warning (importers' remarks)
};

inline constexpr std::size_t issue_count = 12;
static_assert(static_cast<std::size_t>(issue::note) + 1 == issue_count, "issue_count out of date");

/// True for the kinds that drop the row.
[[nodiscard]] constexpr bool is_rejection(issue k) noexcept {
  return static_cast<unsigned>(k) <= static_cast<unsigned>(issue::line_too_long);
}

/// A short snake_case name for summaries ("bad_number", ...).
[[nodiscard]] constexpr std::string_view name(issue k) noexcept {
  switch (k) {
    case issue::bad_number: return "bad_number";
    case issue::non_finite: return "non_finite";
    case issue::missing_value: return "missing_value";
    case issue::out_of_range: return "out_of_range";
    case issue::time_not_increasing: return "time_not_increasing";
    case issue::wrong_field_count: return "wrong_field_count";
    case issue::malformed_row: return "malformed_row";
    case issue::line_too_long: return "line_too_long";
    case issue::attitude_dropped: return "attitude_dropped";
    case issue::optional_value_dropped: return "optional_value_dropped";
    case issue::time_gap: return "time_gap";
    case issue::note: return "note";
  }
  return "note";
}

/// One kept message.
struct diagnostic {
  issue kind = issue::note;
  std::string file;
  std::size_t line = 0;
  std::size_t column = 0;
  std::string message;

  /// `file:line:column: message`, like io_error::what().
  [[nodiscard]] std::string to_string() const {
    return format_position(file, line, column) + ": " + message;
  }
};

/// Counts every reported problem by kind and keeps the first few messages of each kind
/// (at most `max_per_kind` of a kind and `max_messages` in all), so that one noisy kind cannot
/// hide the others and memory stays bounded.
class diagnostics {
 public:
  explicit diagnostics(std::size_t max_messages = 32, std::size_t max_per_kind = 5)
      : max_messages_(max_messages), max_per_kind_(max_per_kind) {}

  /// Whether a report of this kind would keep its message: callers may skip formatting it.
  [[nodiscard]] bool wants_message(issue k) const noexcept {
    return messages_.size() < max_messages_ && kept_[index(k)] < max_per_kind_;
  }

  /// Counts one problem and keeps its message if there is room.
  void report(issue k, std::string_view file, std::size_t line, std::size_t column,
              std::string_view message) {
    ++counts_[index(k)];
    if (wants_message(k)) {
      ++kept_[index(k)];
      messages_.push_back({k, std::string(file), line, column, std::string(message)});
    }
  }

  /// How many problems of a kind were reported.
  [[nodiscard]] std::size_t count(issue k) const noexcept { return counts_[index(k)]; }
  /// Rows dropped, all kinds together.
  [[nodiscard]] std::size_t rejected_rows() const noexcept {
    std::size_t n = 0;
    for (std::size_t i = 0; i < issue_count; ++i)
      if (is_rejection(static_cast<issue>(i))) n += counts_[i];
    return n;
  }
  /// Every problem reported, kept or not.
  [[nodiscard]] std::size_t total() const noexcept {
    std::size_t n = 0;
    for (std::size_t c : counts_) n += c;
    return n;
  }
  [[nodiscard]] bool empty() const noexcept { return total() == 0; }
  /// The kept messages, in the order reported.
  [[nodiscard]] const std::vector<diagnostic>& messages() const noexcept { return messages_; }

  /// Human-readable warnings: the kept messages, then one line per kind whose count exceeds
  /// what was kept ("1234 rows in all: bad_number (5 shown)").
  [[nodiscard]] std::vector<std::string> summary() const {
    std::vector<std::string> out;
    out.reserve(messages_.size() + issue_count);
    for (const diagnostic& d : messages_) out.push_back(d.to_string());
    for (std::size_t i = 0; i < issue_count; ++i) {
      if (counts_[i] > kept_[i]) {
        const issue k = static_cast<issue>(i);
        out.push_back(std::to_string(counts_[i]) + (is_rejection(k) ? " rows rejected" : " times") +
                      " in all: " + std::string(name(k)) + " (" + std::to_string(kept_[i]) +
                      " shown)");
      }
    }
    return out;
  }

  /// Adds another sink's counts and messages (within this sink's bounds).
  void merge(const diagnostics& other) {
    for (std::size_t i = 0; i < issue_count; ++i) {
      counts_[i] += other.counts_[i] - other.kept_[i];  // the kept ones count in report() below
    }
    for (const diagnostic& d : other.messages_) report(d.kind, d.file, d.line, d.column, d.message);
  }

 private:
  static constexpr std::size_t index(issue k) noexcept { return static_cast<std::size_t>(k); }

  std::size_t max_messages_;
  std::size_t max_per_kind_;
  std::array<std::size_t, issue_count> counts_{};
  std::array<std::size_t, issue_count> kept_{};
  std::vector<diagnostic> messages_;
};

}  // namespace autocal::io
