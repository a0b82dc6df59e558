/// \file time_order.hpp
/// The time order of one stream of samples (a file, or one sensor's records in a file), shared by
/// the trip reader and every importer, so that one absurd time costs its own row only.
///
/// The rule (`time_order`, times in seconds, rows in file order; the accepted rows are an
/// increasing sequence):
/// - a row whose time does not exceed the last accepted one is rejected (`time_not_increasing`:
///   "time repeats" / "time goes backwards");
/// - a row that steps forward by more than `time_jump_s` over the last accepted one, and the
///   first row of the stream, are held until the next row: when that row's time is above the
///   held one, the held row is accepted (a genuine gap: kept, with a `time_gap` notice when longer
///   than `gap_warning_s`); when it lies between the last accepted time and the held one, the held
///   row is the outlier and is rejected (`out_of_range`, "rejected as an outlier"), and that row is
///   judged against the last accepted one; a row below both is rejected as going backwards and
///   the held row waits for the next;
/// - for the first row (nothing accepted yet) a second row below it is held too, and the third
///   decides: above the first, the second is rejected (going backwards); between the two, the
///   first is the outlier;
/// - a held jump with no row after it is accepted when at most `max_unconfirmed_jump_s` (one day)
///   long, else rejected as an outlier.
///
/// Where a rejection goes: the `Table` passed to each call (not kept), which provides
/// `reject_at(issue, line, column, message)`, `notice_at(...)`, `wanted(issue)` (whether a
/// message of that kind is used: callers skip formatting it otherwise), `count_accepted()` and
/// `time_label()` (the prefix naming the time in an outlier message, e.g. "column 't': "). The
/// trip reader's table_reader (trip.hpp) is one; `stream_reporter` below is one for importers
/// that read their rows without it (a wide CSV row, typed records, .npy arrays).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>

#include "autocal/io/error.hpp"

namespace autocal::io::detail {

/// A decimal for messages with `digits` significant digits (1..17).
[[nodiscard]] inline std::string number_text(double v, int digits) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", digits < 1 ? 1 : digits > 17 ? 17 : digits, v);
  return std::string(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
}

/// Compact decimal for messages (6 significant digits).
[[nodiscard]] inline std::string short_number(double v) { return number_text(v, 6); }

/// The thresholds of the rule (seconds).
struct time_order_options {
  /// A gap between consecutive accepted samples longer than this gives a `time_gap` notice.
  double gap_warning_s = 60.0;
  /// A forward step longer than this is held until the next row confirms it.
  double time_jump_s = 1.0;
  /// A held jump still unconfirmed at the end is accepted when at most this long, else rejected.
  double max_unconfirmed_jump_s = 86400.0;
  /// Significant digits of the times in messages (6 in the trip reader; the importers use 13, so
  /// that a UNIX time shows its milliseconds).
  int time_digits = 6;
};

/// The rule as the importers of phone-app formats apply it (to each stream, on its own clock in
/// seconds): the thresholds of their `import_options` (`gap_warning_s`, `time_jump_s`,
/// `max_unconfirmed_jump_s`), times in messages with 13 significant digits.
template <class ImportOptions>
[[nodiscard]] time_order_options importer_time_rule(const ImportOptions& o) noexcept {
  time_order_options r;
  r.gap_warning_s = o.gap_warning_s;
  r.time_jump_s = o.time_jump_s;
  r.max_unconfirmed_jump_s = o.max_unconfirmed_jump_s;
  r.time_digits = 13;
  return r;
}

/// A row that parsed, waiting for its time-order decision.
template <class Sample>
struct held_row {
  Sample sample{};
  /// Its time (s).
  double t = 0.0;
  std::size_t line = 0;
  /// Where its time field starts.
  std::size_t column = 0;
};

/// Counting and reporting for a `time_order` over rows that are not read by a table_reader: one
/// file, one label for its time. Without a sink (a re-reading pass whose problems were reported
/// already) it only counts.
class stream_reporter {
 public:
  stream_reporter(diagnostics* sink, std::string file, std::string time_label)
      : sink_(sink), file_(std::move(file)), label_(std::move(time_label)) {}

  void reject_at(issue k, std::size_t line, std::size_t column, std::string_view msg) {
    ++rejected_;
    if (sink_ != nullptr) sink_->report(k, file_, line, column, msg.empty() ? name(k) : msg);
  }
  void notice_at(issue k, std::size_t line, std::size_t column, std::string_view msg) {
    if (sink_ != nullptr) sink_->report(k, file_, line, column, msg);
  }
  [[nodiscard]] bool wanted(issue k) const noexcept { return sink_ != nullptr && sink_->wants_message(k); }
  void count_accepted() noexcept { ++accepted_; }
  [[nodiscard]] const std::string& time_label() const noexcept { return label_; }

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::size_t accepted() const noexcept { return accepted_; }
  [[nodiscard]] std::size_t rejected() const noexcept { return rejected_; }

 private:
  diagnostics* sink_;
  std::string file_, label_;
  std::size_t accepted_ = 0, rejected_ = 0;
};

/// The time order of one stream (the rule is in the file comment): takes the rows that parsed,
/// in file order, and yields the accepted ones, each once the rows after it have settled whether
/// its time fits. Holds at most two rows and yields at most two per row offered; allocates
/// nothing.
template <class Sample>
class time_order {
 public:
  time_order() : time_order(time_order_options{}) {}
  explicit time_order(const time_order_options& o)
      : gap_s_(o.gap_warning_s),
        jump_s_(o.time_jump_s),
        max_unconfirmed_s_(o.max_unconfirmed_jump_s),
        digits_(o.time_digits) {}

  /// The next row that parsed, in file order. The rows it makes ready (at most two) must be taken
  /// (pop_row) before the next offer; next_row and push do that.
  template <class Table>
  void offer(Table& table, const held_row<Sample>& h) {
    if (has_alt_) {  // first row P held, second row A below it: h decides which is out of order
      if (h.t > pending_.t) {
        reject_backwards(table, alt_, pending_.t, pending_.line);
        has_alt_ = false;
        confirm(table);
      } else if (h.t > alt_.t) {
        reject_first(table, h);
        pending_ = alt_;
        has_alt_ = false;
        confirm(table);
      } else {
        reject_backwards(table, h, alt_.t, alt_.line);
        return;
      }
    } else if (has_pending_) {  // a jump (or the first row) held: does h continue from it?
      if (h.t > pending_.t) {
        confirm(table);
      } else if (h.t == pending_.t) {
        reject_backwards(table, h, pending_.t, pending_.line);
        return;
      } else if (!has_last_) {
        alt_ = h;
        has_alt_ = true;
        return;
      } else if (h.t > last_t_) {
        reject_jump(table, h);
        has_pending_ = false;
      } else {
        reject_backwards(table, h, last_t_, last_line_);
        return;
      }
    }
    if (has_last_ && !(h.t > last_t_)) {
      reject_backwards(table, h, last_t_, last_line_);
      return;
    }
    if (!has_last_ || h.t - last_t_ > jump_s_) {
      pending_ = h;
      has_pending_ = true;
      return;
    }
    accept(table, h);
  }

  /// As offer(), but when nothing is held or ready and h continues the order (later than the last
  /// accepted row, by at most time_jump_s), h is accepted at once and not stored: true, and the
  /// caller takes h as it is (the common case, without a copy). Else false, and h went to offer().
  template <class Table>
  bool offer_in_order(Table& table, const held_row<Sample>& h) {
    if (take_in_order(table, h.t, h.line, h.column)) return true;
    offer(table, h);
    return false;
  }

  /// The common case of offer_in_order for a row not yet made into a held_row: when a row at time
  /// t (line, column) is accepted at once, accepts it (true); else does nothing (false), and the
  /// caller offers the row.
  template <class Table>
  bool take_in_order(Table& table, double t, std::size_t line, std::size_t column) {
    if (has_alt_ || has_pending_ || ready_begin_ != ready_end_ || !has_last_ || !(t > last_t_) ||
        t - last_t_ > jump_s_)
      return false;
    take(table, t, line, column);
    return true;
  }

  /// Offers h and hands each row now accepted, in order, to `take(const held_row<Sample>&)` (h
  /// itself, without a copy, in the common case).
  template <class Table, class Take>
  void push(Table& table, const held_row<Sample>& h, Take&& take) {
    if (offer_in_order(table, h)) {
      take(h);
      return;
    }
    drain(take);
  }

  /// At the end of the stream: decides on the rows still held and hands the accepted ones to
  /// `take`, in order.
  template <class Table, class Take>
  void finish(Table& table, Take&& take) {
    finish(table);
    drain(take);
  }

  /// At the end of the stream: decides on the rows still held.
  template <class Table>
  void finish(Table& table) {
    if (has_alt_) {
      reject_backwards(table, alt_, pending_.t, pending_.line);
      has_alt_ = false;
    }
    if (!has_pending_) return;
    if (!has_last_ || pending_.t - last_t_ <= max_unconfirmed_s_) {
      confirm(table);
      return;
    }
    has_pending_ = false;
    table.reject_at(issue::out_of_range, pending_.line, pending_.column,
                    !table.wanted(issue::out_of_range)
                        ? std::string()
                        : table.time_label() + "time " + time_text(pending_.t) + " jumps " +
                              short_number(pending_.t - last_t_) + " s ahead of the previous row (line " +
                              std::to_string(last_line_) + "), more than " + short_number(max_unconfirmed_s_) +
                              " s, and no later row confirms it: rejected as an outlier");
  }

  /// The next accepted row of the stream: a ready one, else rows read by `read_row` (which parses
  /// the next row into `row`; false at the end of the stream) until one is ready; nullptr at the
  /// end, once the rows still held are decided. The row pointed to (`row` itself, or one held
  /// here) is valid until the next call.
  template <class Table, class ReadRow>
  const held_row<Sample>* next_row(Table& table, const held_row<Sample>& row, ReadRow&& read_row) {
    for (;;) {
      if (ready_begin_ != ready_end_) {
        const held_row<Sample>* r = &ready_[ready_begin_++];
        if (ready_begin_ == ready_end_) ready_begin_ = ready_end_ = 0;
        return r;
      }
      if (done_) return nullptr;
      if (read_row()) {
        if (offer_in_order(table, row)) return &row;
        continue;
      }
      done_ = true;
      finish(table);
    }
  }

  /// As next_row, the sample only: false at the end.
  template <class Table, class ReadRow>
  bool next(Table& table, const held_row<Sample>& row, Sample& out, ReadRow&& read_row) {
    const held_row<Sample>* r = next_row(table, row, read_row);
    if (r == nullptr) return false;
    out = r->sample;
    return true;
  }

  /// The next accepted row (sample, time, line, column), if one is ready.
  bool pop_row(held_row<Sample>& out) {
    if (ready_begin_ == ready_end_) return false;
    out = ready_[ready_begin_++];
    if (ready_begin_ == ready_end_) ready_begin_ = ready_end_ = 0;
    return true;
  }

 private:
  [[nodiscard]] std::string time_text(double t) const { return number_text(t, digits_); }

  template <class Take>
  void drain(Take& take) {
    while (ready_begin_ != ready_end_) take(ready_[ready_begin_++]);
    ready_begin_ = ready_end_ = 0;
  }

  /// Accepts the row at time t: the gap notice, the new reference, the count.
  template <class Table>
  void take(Table& table, double t, std::size_t line, std::size_t column) {
    if (has_last_ && t - last_t_ > gap_s_)
      table.notice_at(issue::time_gap, line, column,
                      "gap of " + short_number(t - last_t_) + " s since the previous sample (line " +
                          std::to_string(last_line_) + ")");
    has_last_ = true;
    last_t_ = t;
    last_line_ = line;
    table.count_accepted();
  }
  /// Accepts h and queues it to be yielded.
  template <class Table>
  void accept(Table& table, const held_row<Sample>& h) {
    take(table, h.t, h.line, h.column);
    ready_[ready_end_++] = h;
  }
  template <class Table>
  void confirm(Table& table) {
    has_pending_ = false;
    accept(table, pending_);
  }

  template <class Table>
  void reject_backwards(Table& table, const held_row<Sample>& h, double ref_t, std::size_t ref_line) {
    table.reject_at(issue::time_not_increasing, h.line, h.column,
                    !table.wanted(issue::time_not_increasing)
                        ? std::string()
                        : std::string(h.t == ref_t ? "time repeats" : "time goes backwards") + ": t = " +
                              time_text(h.t) + " after " + time_text(ref_t) + " (line " +
                              std::to_string(ref_line) + ")");
  }
  /// The held jump is an outlier: h, after it, goes back before it (but not before the row
  /// before it).
  template <class Table>
  void reject_jump(Table& table, const held_row<Sample>& h) {
    table.reject_at(issue::out_of_range, pending_.line, pending_.column,
                    !table.wanted(issue::out_of_range)
                        ? std::string()
                        : table.time_label() + "time " + time_text(pending_.t) + " jumps " +
                              short_number(pending_.t - last_t_) + " s ahead of the previous row (line " +
                              std::to_string(last_line_) + ") and the next row (line " + std::to_string(h.line) +
                              ", t = " + time_text(h.t) + ") goes back before it: rejected as an outlier");
  }
  /// The held first row is an outlier: the two rows after it are below it, in order.
  template <class Table>
  void reject_first(Table& table, const held_row<Sample>& h) {
    table.reject_at(issue::out_of_range, pending_.line, pending_.column,
                    !table.wanted(issue::out_of_range)
                        ? std::string()
                        : table.time_label() + "time " + time_text(pending_.t) +
                              " of the first row is ahead of the two rows that follow (line " +
                              std::to_string(alt_.line) + ", t = " + time_text(alt_.t) + "; line " +
                              std::to_string(h.line) + ", t = " + time_text(h.t) +
                              "): rejected as an outlier");
  }

  double gap_s_, jump_s_, max_unconfirmed_s_;
  int digits_;
  bool done_ = false;
  bool has_last_ = false;
  double last_t_ = 0.0;
  std::size_t last_line_ = 0;
  bool has_pending_ = false, has_alt_ = false;
  held_row<Sample> pending_{}, alt_{};
  held_row<Sample> ready_[2]{};
  std::size_t ready_begin_ = 0, ready_end_ = 0;
};

}  // namespace autocal::io::detail
