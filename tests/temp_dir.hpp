// Test helpers: a fresh directory under the system temp directory (removed at the end of the test), and whole-file reads and writes.
#pragma once

#include <atomic>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>

struct temp_dir {
  std::filesystem::path path;
  explicit temp_dir(const std::string& name) {
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("autocal_test_" + name + "_" + std::to_string(rd()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~temp_dir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  temp_dir(const temp_dir&) = delete;
  temp_dir& operator=(const temp_dir&) = delete;
};

#include <fstream>
#include <optional>
#include <sstream>

#include "autocal/io/error.hpp"

/// The whole content of a file (empty when unreadable).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Writes `bytes` to a file, replacing it.
inline void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// The io_error `f` throws, if any.
template <class F>
std::optional<autocal::io::io_error> catch_io(F&& f) {
  try {
    f();
  } catch (const autocal::io::io_error& e) {
    return e;
  }
  return std::nullopt;
}

/// The kept diagnostic at a line (of a file whose name ends with `file_end`), if any.
inline const autocal::io::diagnostic* find_at(const autocal::io::diagnostics& d, std::size_t line,
                                              const std::string& file_end = "") {
  for (const autocal::io::diagnostic& m : d.messages())
    if (m.line == line && m.file.size() >= file_end.size() &&
        m.file.compare(m.file.size() - file_end.size(), file_end.size(), file_end) == 0)
      return &m;
  return nullptr;
}
