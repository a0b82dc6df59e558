/// \file npy.hpp
/// A reader for NumPy .npy files (format versions 1.0, 2.0 and 3.0).
///
/// Supported: dtypes `f4`, `f8`, `i1`, `i2`, `i4`, `i8`, `u1`, `u2`, `u4`, `u8`, `b1` in little-
/// or big-endian (`<`, `>`, `=` native, `|` for one-byte types); 0-D, 1-D and 2-D shapes; C and
/// Fortran order. The result is always a row-major 2-D array of double: a 1-D array of n values
/// is n x 1, a 0-D array 1 x 1. 64-bit integers beyond 2^53 lose precision in double.
///
/// Anything else (structured or object dtypes, complex, float16, 3-D and more, a header that is
/// not a well-formed dict, a data section shorter or longer than the header says) is an
/// io_error. Header errors point at `file:1:column`, the column being the 1-based byte offset
/// in the file; size errors name the file alone. No input makes the reader crash or allocate
/// more than the header's size (bounded by `npy_options::max_elements`) once the file size
/// confirms it.
///
/// **Streaming.** `npy_reader` reads the rows of an array one at a time in constant memory: it
/// holds one block of rows (at most 64 Ki values, `block_rows` rows) and refills it from the file
/// as the rows are consumed. A C-ordered array is one contiguous read per block; a Fortran-
/// ordered 2-D array (column after column on disk, as comma2k19 stores its `value` arrays) is read
/// with one seek per column per block: column c of rows [r0, r0 + m) is the `m` elements at
/// `data_offset + (c * rows + r0) * itemsize`. `read_npy` / `parse_npy` read every row of an
/// npy_reader into an npy_array (one code path for both).
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "autocal/io/error.hpp"
#include "autocal/io/progress.hpp"

namespace autocal::io {

/// Reader limits.
struct npy_options {
  /// Largest accepted element count (the result holds 8 bytes per element).
  std::uint64_t max_elements = std::uint64_t(1) << 28;
  /// Largest accepted header length in bytes.
  std::size_t max_header_bytes = std::size_t(1) << 20;
};

/// The element type of a .npy file.
struct npy_dtype {
  char kind = 'f';        ///< 'f' float, 'i' signed, 'u' unsigned, 'b' bool
  std::size_t size = 8;   ///< bytes per element
  bool big_endian = false;
};

/// What the header says.
struct npy_header {
  int major = 1;
  int minor = 0;
  npy_dtype dtype;
  bool fortran_order = false;
  std::vector<std::uint64_t> shape;
  /// Offset of the data section from the start of the file.
  std::size_t data_offset = 0;
  /// Number of elements (product of the shape).
  std::uint64_t elements = 1;
};

/// A 2-D array of double, row-major.
struct npy_array {
  std::size_t rows = 0;
  std::size_t cols = 0;
  /// Dimensions in the file (0, 1 or 2).
  std::size_t ndim = 0;
  std::vector<double> values;

  [[nodiscard]] double operator()(std::size_t r, std::size_t c) const { return values[r * cols + c]; }
  [[nodiscard]] bool empty() const noexcept { return values.empty(); }
};

namespace detail {

/// Parser of the header's Python dict literal, e.g.
/// `{'descr': '<f8', 'fortran_order': False, 'shape': (6256, 3), }`.
class npy_header_parser {
 public:
  npy_header_parser(std::string_view text, std::size_t file_offset, const std::string& name)
      : s_(text), base_(file_offset), name_(name) {}

  void parse(npy_header& h) {
    bool have_descr = false, have_order = false, have_shape = false;
    skip_ws();
    expect('{');
    for (;;) {
      skip_ws();
      if (peek() == '}') {
        ++i_;
        break;
      }
      const std::size_t key_at = i_;
      const std::string key = string_literal();
      skip_ws();
      expect(':');
      skip_ws();
      if (key == "descr") {
        const std::size_t at = i_;
        if (peek() != '\'' && peek() != '"')
          fail(at, "unsupported dtype: only simple dtypes such as '<f8' are read (no structured dtypes)");
        h.dtype = dtype(string_literal(), at);
        have_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = boolean();
        have_order = true;
      } else if (key == "shape") {
        shape(h.shape);
        have_shape = true;
      } else {
        fail(key_at, "unexpected key '" + key + "' in the .npy header");
      }
      skip_ws();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      skip_ws();
      expect('}');
      break;
    }
    skip_ws();
    if (i_ != s_.size()) fail(i_, "unexpected text after the header dict");
    if (!have_descr) fail(0, "the .npy header has no 'descr'");
    if (!have_order) fail(0, "the .npy header has no 'fortran_order'");
    if (!have_shape) fail(0, "the .npy header has no 'shape'");
  }

 private:
  [[noreturn]] void fail(std::size_t at, const std::string& msg) const {
    throw io_error(name_, 1, base_ + at + 1, msg);
  }
  [[nodiscard]] char peek() const noexcept { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_ws() noexcept {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  void expect(char c) {
    if (peek() != c || i_ >= s_.size()) fail(i_, std::string("expected '") + c + "' in the .npy header");
    ++i_;
  }
  std::string string_literal() {
    const char q = peek();
    if (i_ >= s_.size() || (q != '\'' && q != '"')) fail(i_, "expected a quoted name in the .npy header");
    const std::size_t start = ++i_;
    while (i_ < s_.size() && s_[i_] != q) {
      if (s_[i_] == '\\' || static_cast<unsigned char>(s_[i_]) < 0x20)
        fail(i_, "unsupported character in a string of the .npy header");
      ++i_;
    }
    if (i_ >= s_.size()) fail(start - 1, "unterminated string in the .npy header");
    std::string out(s_.substr(start, i_ - start));
    ++i_;
    if (out.size() > 64) fail(start, "string too long in the .npy header");
    return out;
  }
  bool boolean() {
    if (s_.substr(i_, 4) == "True") {
      i_ += 4;
      return true;
    }
    if (s_.substr(i_, 5) == "False") {
      i_ += 5;
      return false;
    }
    fail(i_, "expected True or False for 'fortran_order'");
  }
  void shape(std::vector<std::uint64_t>& out) {
    out.clear();
    expect('(');
    for (;;) {
      skip_ws();
      if (peek() == ')') {
        ++i_;
        break;
      }
      const std::size_t at = i_;
      std::uint64_t v = 0;
      std::size_t digits = 0;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
        const std::uint64_t d = static_cast<std::uint64_t>(s_[i_] - '0');
        if (v > (std::numeric_limits<std::uint64_t>::max() - d) / 10) fail(at, "dimension too large");
        v = v * 10 + d;
        ++i_;
        ++digits;
      }
      if (digits == 0) fail(at, "expected a non-negative integer dimension in 'shape'");
      if (i_ < s_.size() && s_[i_] == 'L') ++i_;  // Python 2 long suffix
      if (out.size() >= 32) fail(at, "too many dimensions");
      out.push_back(v);
      skip_ws();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      expect(')');
      break;
    }
  }
  npy_dtype dtype(const std::string& d, std::size_t at) const {
    npy_dtype t;
    if (d.size() < 3) fail(at, "unsupported dtype '" + d + "'");
    const char order = d[0];
    t.kind = d[1];
    std::size_t size = 0;
    for (std::size_t k = 2; k < d.size(); ++k) {
      if (d[k] < '0' || d[k] > '9' || size > 1000) fail(at, "unsupported dtype '" + d + "'");
      size = size * 10 + static_cast<std::size_t>(d[k] - '0');
    }
    t.size = size;
    bool ok = false;
    switch (t.kind) {
      case 'f': ok = size == 4 || size == 8; break;
      case 'i':
      case 'u': ok = size == 1 || size == 2 || size == 4 || size == 8; break;
      case 'b': ok = size == 1; break;
      default: ok = false;
    }
    if (!ok) fail(at, "unsupported dtype '" + d + "' (read: f4 f8 i1 i2 i4 i8 u1 u2 u4 u8 b1)");
    const std::uint16_t probe = 1;
    unsigned char first = 0;
    std::memcpy(&first, &probe, 1);
    const bool host_big = first == 0;
    switch (order) {
      case '<': t.big_endian = false; break;
      case '>': t.big_endian = true; break;
      case '=': t.big_endian = host_big; break;
      case '|':
        if (size != 1) fail(at, "dtype '" + d + "': byte order '|' is only for one-byte types");
        t.big_endian = false;
        break;
      default: fail(at, "unsupported byte order in dtype '" + d + "'");
    }
    return t;
  }

  std::string_view s_;
  std::size_t base_;
  const std::string& name_;
  std::size_t i_ = 0;
};

/// One element's bytes as double.
[[nodiscard]] inline double npy_element(const unsigned char* p, const npy_dtype& t) noexcept {
  std::uint64_t u = 0;
  for (std::size_t k = 0; k < t.size; ++k) {
    const std::size_t src = t.big_endian ? k : t.size - 1 - k;  // most significant byte first
    u = (u << 8) | p[src];
  }
  switch (t.kind) {
    case 'f':
      if (t.size == 8) {
        double d = 0;
        std::memcpy(&d, &u, 8);
        return d;
      } else {
        const std::uint32_t u32 = static_cast<std::uint32_t>(u);
        float f = 0;
        std::memcpy(&f, &u32, 4);
        return static_cast<double>(f);
      }
    case 'i': {
      const unsigned bits = static_cast<unsigned>(t.size * 8);
      if (bits < 64 && (u >> (bits - 1)) != 0) u |= ~std::uint64_t(0) << bits;  // sign-extend
      std::int64_t s = 0;
      std::memcpy(&s, &u, 8);
      return static_cast<double>(s);
    }
    case 'u': return static_cast<double>(u);
    case 'b': return u != 0 ? 1.0 : 0.0;
    default: return 0.0;
  }
}

/// Little-endian unsigned of n bytes.
[[nodiscard]] inline std::uint32_t npy_le(const unsigned char* p, std::size_t n) noexcept {
  std::uint32_t v = 0;
  for (std::size_t k = n; k-- > 0;) v = (v << 8) | p[k];
  return v;
}

/// Parses the preamble and header from the first bytes of a file; `total` is the file size.
/// Reads more header bytes through `read_at(offset, n, dst)` as needed.
template <class ReadAt>
npy_header parse_npy_header(const std::string& name, std::uint64_t total, ReadAt&& read_at,
                            const npy_options& options) {
  unsigned char pre[12] = {};
  const std::size_t got = read_at(0, total < 12 ? static_cast<std::size_t>(total) : 12, pre);
  static constexpr unsigned char magic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (got < 10 || std::memcmp(pre, magic, 6) != 0) {
    if (got >= 6 && std::memcmp(pre, magic, 6) == 0) throw io_error(name, 0, 0, "truncated .npy header");
    throw io_error(name, 1, 1, "not a .npy file (no \\x93NUMPY magic)");
  }
  npy_header h;
  h.major = pre[6];
  h.minor = pre[7];
  std::size_t len = 0;
  std::size_t start = 0;
  if (h.major == 1) {
    len = npy_le(pre + 8, 2);
    start = 10;
  } else if (h.major == 2 || h.major == 3) {
    if (got < 12) throw io_error(name, 0, 0, "truncated .npy header");
    len = npy_le(pre + 8, 4);
    start = 12;
  } else {
    throw io_error(name, 1, 7, "unsupported .npy format version " + std::to_string(h.major) + "." +
                                   std::to_string(h.minor));
  }
  if (len > options.max_header_bytes) throw io_error(name, 1, 9, "the .npy header is too long");
  if (start + len > total)
    throw io_error(name, 0, 0, "truncated .npy header: " + std::to_string(len) + " header bytes announced, " +
                                   std::to_string(total - start) + " in the file");
  std::string text(len, '\0');
  if (len > 0 && read_at(start, len, reinterpret_cast<unsigned char*>(text.data())) != len)
    throw io_error(name, 0, 0, "truncated .npy header");
  npy_header_parser(text, start, name).parse(h);
  h.data_offset = start + len;
  if (h.shape.size() > 2)
    throw io_error(name, 0, 0, "unsupported shape: " + std::to_string(h.shape.size()) +
                                   " dimensions (read: 0-D, 1-D and 2-D arrays)");
  h.elements = 1;
  for (std::uint64_t d : h.shape) {
    if (d != 0 && h.elements > options.max_elements / d)
      throw io_error(name, 0, 0, "array too large (more than " + std::to_string(options.max_elements) + " elements)");
    h.elements *= d;
  }
  if (h.elements > options.max_elements)
    throw io_error(name, 0, 0, "array too large (more than " + std::to_string(options.max_elements) + " elements)");
  const std::uint64_t bytes = h.elements * h.dtype.size;
  const std::uint64_t have = total - h.data_offset;
  if (have != bytes) {
    std::string shape;
    for (std::size_t k = 0; k < h.shape.size(); ++k) shape += (k ? "x" : "") + std::to_string(h.shape[k]);
    if (shape.empty()) shape = "scalar";
    throw io_error(name, 0, 0,
                   std::string(have < bytes ? "truncated" : "trailing bytes") + ": the header announces " + shape +
                       " elements of " + std::to_string(h.dtype.size) + " bytes = " + std::to_string(bytes) +
                       " data bytes, the file holds " + std::to_string(have));
  }
  return h;
}

}  // namespace detail

/// Reads the rows of a .npy array one at a time (see the file comment). Row i of an n-D array
/// (n = 0, 1, 2) is `cols()` values: a 1-D array of n values has n rows of one value, a 0-D array
/// one row of one value.
class npy_reader {
 public:
  /// Opens a file (any name); throws io_error when it cannot be opened or its header is bad.
  explicit npy_reader(const std::filesystem::path& file, const npy_options& options = {},
                      std::size_t block_rows = 4096)
      : name_(file.string()) {
    file_.reset(std::fopen(name_.c_str(), "rb"));
    if (!file_) {
      const int err = errno;
      throw io_error(name_, 0, 0, "cannot open: " + std::error_code(err, std::generic_category()).message());
    }
    std::error_code ec;
    const std::uintmax_t total = std::filesystem::file_size(file, ec);
    if (ec) throw io_error(name_, 0, 0, "cannot read the file size: " + ec.message());
    init(total, options, block_rows);
  }

  /// Reads a .npy image held in memory (which must outlive the reader); `name` names it in errors.
  npy_reader(std::string_view bytes, std::string name, const npy_options& options = {},
             std::size_t block_rows = 4096)
      : name_(std::move(name)), memory_(bytes), from_memory_(true) {
    init(bytes.size(), options, block_rows);
  }

  npy_reader(npy_reader&&) noexcept = default;
  npy_reader& operator=(npy_reader&&) noexcept = default;
  npy_reader(const npy_reader&) = delete;
  npy_reader& operator=(const npy_reader&) = delete;
  ~npy_reader() = default;

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] const npy_header& header() const noexcept { return header_; }
  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t cols() const noexcept { return cols_; }
  /// Dimensions in the file (0, 1 or 2).
  [[nodiscard]] std::size_t ndim() const noexcept { return header_.shape.size(); }
  /// 0-based index of the next row `next()` returns.
  [[nodiscard]] std::size_t position() const noexcept { return next_row_; }

  /// Counts the data bytes read into `p` (progress of an import); not owned, may be null.
  void count_into(read_progress* p) noexcept { progress_ = p; }

  /// The next row (`cols()` values, valid until the next call), or nullptr after the last one.
  /// Throws io_error when the file cannot be read.
  const double* next() {
    if (next_row_ >= rows_) return nullptr;
    if (next_row_ >= block_begin_ + block_size_) fill(next_row_);
    const double* row = block_.data() + (next_row_ - block_begin_) * cols_;
    ++next_row_;
    return row;
  }

  /// Starts again from the first row.
  void rewind() noexcept {
    next_row_ = 0;
    block_begin_ = 0;
    block_size_ = 0;
  }

 private:
  struct closer {
    void operator()(std::FILE* f) const noexcept {
      if (f != nullptr) std::fclose(f);
    }
  };

  void init(std::uint64_t total, const npy_options& options, std::size_t block_rows) {
    auto read_at = [this](std::uint64_t off, std::size_t n, unsigned char* dst) { return read_bytes(off, n, dst); };
    header_ = detail::parse_npy_header(name_, total, read_at, options);
    const std::size_t nd = header_.shape.size();
    rows_ = nd >= 1 ? static_cast<std::size_t>(header_.shape[0]) : 1;
    cols_ = nd == 2 ? static_cast<std::size_t>(header_.shape[1]) : 1;
    if (cols_ == 0) rows_ = 0;  // no values to return: a row of nothing is no row
    fortran_ = header_.fortran_order && nd == 2;
    const std::size_t cap = std::max<std::size_t>(1, (std::size_t(1) << 16) / std::max<std::size_t>(cols_, 1));
    block_rows_ = std::max<std::size_t>(1, std::min(block_rows, cap));
  }

  [[nodiscard]] std::size_t read_bytes(std::uint64_t off, std::size_t n, unsigned char* dst) {
    if (from_memory_) {
      if (off >= memory_.size()) return 0;
      const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(n, memory_.size() - off));
      std::memcpy(dst, memory_.data() + off, m);
      return m;
    }
    if (off > static_cast<std::uint64_t>(std::numeric_limits<long>::max())) return 0;
    if (std::fseek(file_.get(), static_cast<long>(off), SEEK_SET) != 0) return 0;
    return std::fread(dst, 1, n, file_.get());
  }

  void read_exact(std::uint64_t off, std::size_t n, unsigned char* dst) {
    if (read_bytes(off, n, dst) != n) throw io_error(name_, 0, 0, "truncated .npy data (read failed)");
    if (progress_ != nullptr) progress_->advance(n);
  }

  void fill(std::size_t first) {
    const std::size_t m = std::min(block_rows_, rows_ - first);
    const std::size_t item = header_.dtype.size;
    block_.resize(m * cols_);
    raw_.resize(m * (fortran_ ? 1 : cols_) * item);
    if (fortran_) {
      for (std::size_t c = 0; c < cols_; ++c) {
        read_exact(header_.data_offset + (static_cast<std::uint64_t>(c) * rows_ + first) * item, m * item, raw_.data());
        for (std::size_t j = 0; j < m; ++j) block_[j * cols_ + c] = detail::npy_element(raw_.data() + j * item, header_.dtype);
      }
    } else {
      read_exact(header_.data_offset + static_cast<std::uint64_t>(first) * cols_ * item, m * cols_ * item, raw_.data());
      for (std::size_t k = 0; k < m * cols_; ++k) block_[k] = detail::npy_element(raw_.data() + k * item, header_.dtype);
    }
    block_begin_ = first;
    block_size_ = m;
  }

  std::string name_;
  std::unique_ptr<std::FILE, closer> file_{};
  std::string_view memory_{};
  bool from_memory_ = false;
  npy_header header_{};
  std::size_t rows_ = 0, cols_ = 1, block_rows_ = 1;
  bool fortran_ = false;
  std::vector<double> block_;
  std::vector<unsigned char> raw_;
  std::size_t block_begin_ = 0, block_size_ = 0, next_row_ = 0;
  read_progress* progress_ = nullptr;
};

namespace detail {
/// Every row of a reader into an array.
[[nodiscard]] inline npy_array read_all_rows(npy_reader& r) {
  npy_array a;
  a.ndim = r.ndim();
  a.rows = a.ndim >= 1 ? static_cast<std::size_t>(r.header().shape[0]) : 1;
  a.cols = a.ndim == 2 ? static_cast<std::size_t>(r.header().shape[1]) : 1;
  a.values.reserve(static_cast<std::size_t>(r.header().elements));
  while (const double* row = r.next()) a.values.insert(a.values.end(), row, row + r.cols());
  return a;
}
}  // namespace detail

/// Parses a .npy image held in memory; `name` is used in error positions.
[[nodiscard]] inline npy_array parse_npy(std::string_view bytes, const std::string& name = "<memory>",
                                         const npy_options& options = {}) {
  npy_reader r(bytes, name, options);
  return detail::read_all_rows(r);
}

/// Reads a .npy file (any name; comma2k19 stores them without an extension).
[[nodiscard]] inline npy_array read_npy(const std::filesystem::path& file, const npy_options& options = {}) {
  npy_reader r(file, options);
  return detail::read_all_rows(r);
}

}  // namespace autocal::io
