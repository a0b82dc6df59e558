// convert_memory: peak memory and throughput of `autocal convert` on long generated logs (issue #4).
//
//   convert_memory [--rows N] [--work DIR] [--keep]
//
// Generates, in DIR (default: a fresh directory under the system's temp directory), a SensorLog
// CSV with SensorLog's full 53-column header (from tests/data/importers/sensorlog) of N and 10 N
// rows at 100 Hz, a Sensor Logger (Android) recording of 2 N and 20 N accelerometer rows with
// gyro, orientation, magnetometer and location files, and a GnssLogger log (the bundled Pixel 4
// log's header lines and record layouts; Accel and Gyro at 100 Hz, Mag at 50 Hz, per second a
// GPS and an FLP fix, 30 Raw and 14 Status lines) of N and 10 N accelerometer records. Each is
// converted to a trip directory in a fresh child process (this program run with --child), twice:
//   stream  the library's streaming path, as `autocal convert` runs it: stream_log -> trip_writer;
//   memory  the in-memory path it replaced: import_log (whole trip in vectors) -> write_trip.
// For each run it prints the child's peak resident set (getrusage via wait4: ru_maxrss), the
// wall time of the conversion, and the throughput in MB/s of input read. A child that only
// starts and exits gives the process's baseline. Nothing is asserted: the figures go into
// docs/importers.md.
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <autocal/io/formats.hpp>
#include <autocal/io/trip.hpp>

namespace fs = std::filesystem;
namespace io = autocal::io;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// A SensorLog log of `rows` rows at 100 Hz, with the real header: the fields autocal reads
/// vary (clock, accelerometer, gyro, a new fix every 100 rows), the others repeat the sample
/// log's first row.
void write_sensorlog(const fs::path& file, std::size_t rows) {
  std::ifstream sample(fs::path(AUTOCAL_SOURCE_DIR) / "tests" / "data" / "importers" / "sensorlog" / "flat_at_rest.csv");
  std::string header_line, first_line;
  std::getline(sample, header_line);
  std::getline(sample, first_line);
  const std::vector<std::string> header = split(header_line);
  std::vector<std::string> row = split(first_line);
  auto col = [&](const char* name) -> std::size_t {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    std::fprintf(stderr, "convert_memory: no column %s in the sample log\n", name);
    std::exit(1);
  };
  const std::size_t c_log = col("loggingTime(txt)"), c_loc = col("locationTimestamp_since1970(s)"),
                    c_lat = col("locationLatitude(WGS84)"), c_lon = col("locationLongitude(WGS84)"),
                    c_speed = col("locationSpeed(m/s)"), c_course = col("locationCourse(\xC2\xB0)"),
                    c_acc_t = col("accelerometerTimestamp_sinceReboot(s)"), c_ax = col("accelerometerAccelerationX(G)"),
                    c_ay = col("accelerometerAccelerationY(G)"), c_az = col("accelerometerAccelerationZ(G)"),
                    c_gyr_t = col("gyroTimestamp_sinceReboot(s)"), c_gx = col("gyroRotationX(rad/s)"),
                    c_mot_t = col("motionTimestamp_sinceReboot(s)");
  std::FILE* f = std::fopen(file.string().c_str(), "wb");
  if (f == nullptr) {
    std::perror(file.string().c_str());
    std::exit(1);
  }
  std::fputs((header_line + "\n").c_str(), f);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  char buf[64];
  std::string line;
  for (std::size_t i = 0; i < rows; ++i) {
    const std::size_t k = i / 100;
    const double t = 213307.51425225 + 0.01 * static_cast<double>(i);
    const long long ms = (10LL * 3600 + 31 * 60 + 37) * 1000 + 97 + 10LL * static_cast<long long>(i);
    const long long sec = ms / 1000;
    std::snprintf(buf, sizeof buf, "%04d-04-%02lld %02lld:%02lld:%02lld.%03lld", 2018, 8 + sec / 86400,
                  (sec / 3600) % 24, (sec / 60) % 60, sec % 60, ms % 1000);
    row[c_log] = buf;
    std::snprintf(buf, sizeof buf, "%.6f", 1523201495.999192 + static_cast<double>(k));
    row[c_loc] = buf;
    std::snprintf(buf, sizeof buf, "%.7f", 48.7758459 + 1e-6 * static_cast<double>(k));
    row[c_lat] = buf;
    std::snprintf(buf, sizeof buf, "%.7f", 9.1829321 + 2e-6 * static_cast<double>(k));
    row[c_lon] = buf;
    std::snprintf(buf, sizeof buf, "%.2f", 10.0 + 0.01 * static_cast<double>(k % 100));
    row[c_speed] = buf;
    std::snprintf(buf, sizeof buf, "%.1f", static_cast<double>((k * 7) % 360));
    row[c_course] = buf;
    std::snprintf(buf, sizeof buf, "%.8f", t);
    row[c_acc_t] = row[c_gyr_t] = row[c_mot_t] = buf;
    std::snprintf(buf, sizeof buf, "%.6f", noise(rng));
    row[c_ax] = buf;
    std::snprintf(buf, sizeof buf, "%.6f", noise(rng));
    row[c_ay] = buf;
    std::snprintf(buf, sizeof buf, "%.6f", -1.0 + noise(rng));
    row[c_az] = buf;
    std::snprintf(buf, sizeof buf, "%.6f", noise(rng));
    row[c_gx] = buf;
    line.clear();
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c > 0) line += ',';
      line += row[c];
    }
    line += '\n';
    std::fputs(line.c_str(), f);
  }
  std::fclose(f);
}

/// A Sensor Logger (Android) recording of `rows` accelerometer rows at 100 Hz: TotalAcceleration,
/// Gyroscope (5 ms later), Orientation, Magnetometer (50 Hz), Location (1 Hz), Metadata.
void write_sensor_logger(const fs::path& dir, std::size_t rows) {
  fs::create_directories(dir);
  const fs::path sample = fs::path(AUTOCAL_SOURCE_DIR) / "tests" / "data" / "importers" / "sensor_logger" / "android_flat";
  fs::copy_file(sample / "Metadata.csv", dir / "Metadata.csv", fs::copy_options::overwrite_existing);
  std::FILE* acc = std::fopen((dir / "TotalAcceleration.csv").string().c_str(), "wb");
  std::FILE* gyr = std::fopen((dir / "Gyroscope.csv").string().c_str(), "wb");
  std::FILE* ori = std::fopen((dir / "Orientation.csv").string().c_str(), "wb");
  std::FILE* mag = std::fopen((dir / "Magnetometer.csv").string().c_str(), "wb");
  std::FILE* loc = std::fopen((dir / "Location.csv").string().c_str(), "wb");
  if (!acc || !gyr || !ori || !mag || !loc) {
    std::perror(dir.string().c_str());
    std::exit(1);
  }
  std::fputs("time,seconds_elapsed,z,y,x\n", acc);
  std::fputs("time,seconds_elapsed,z,y,x\n", gyr);
  std::fputs("time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n", ori);
  std::fputs("time,seconds_elapsed,z,y,x\n", mag);
  std::fputs(
      "time,seconds_elapsed,bearingAccuracy,speedAccuracy,verticalAccuracy,horizontalAccuracy,speed,bearing,altitude,"
      "longitude,latitude\n",
      loc);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 0.05);
  const long long t0 = 1714550400000000000LL;
  for (std::size_t i = 0; i < rows; ++i) {
    const long long t = t0 + 10000000LL * static_cast<long long>(i);
    const double e = 0.01 * static_cast<double>(i);
    std::fprintf(acc, "%lld,%.2f,%.9f,%.9f,%.9f\n", t, e, 9.7559 + noise(rng), 0.8547 + noise(rng),
                 -0.5113 + noise(rng));
    std::fprintf(gyr, "%lld,%.3f,%.9f,%.9f,%.9f\n", t + 5000000LL, e + 0.005, noise(rng), noise(rng), noise(rng));
    std::fprintf(ori,
                 "%lld,%.2f,-0.3405045635949143,0.009661276193206102,0.04991929288513688,0.938867065196774,"
                 "0.05235987755982989,-0.08726646259971647,0.6981317007977318\n",
                 t, e);
    if (i % 2 == 0)
      std::fprintf(mag, "%lld,%.2f,%.4f,%.4f,%.4f\n", t, e, -41.0 + noise(rng), -20.0 + noise(rng), 12.5 + noise(rng));
    if (i % 100 == 0)
      std::fprintf(loc, "%lld,%.2f,45.0,1.5,3.5,4.25,%.2f,%.1f,260.75,%.6f,%.6f\n", t, e,
                   8.0 + 0.01 * static_cast<double>(i % 1000), static_cast<double>((i / 100) % 360),
                   -3.7038 + 1e-6 * static_cast<double>(i / 100), 40.4168 + 1e-6 * static_cast<double>(i / 100));
  }
  for (std::FILE* f : {acc, gyr, ori, mag, loc}) std::fclose(f);
}

/// A GnssLogger log with `rows` accelerometer records (see the file comment).
void write_gnsslogger(const fs::path& file, std::size_t rows) {
  std::ifstream sample(fs::path(AUTOCAL_SOURCE_DIR) / "tests" / "data" / "importers" / "gnsslogger" /
                       "Pixel4_GnssLog.txt");
  std::string line, header, raw, status;
  while (std::getline(sample, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') header += line + "\n";
    if (raw.empty() && line.rfind("Raw,", 0) == 0) raw = line.substr(line.find(',', 4));  // after utcTimeMillis
    if (status.empty() && line.rfind("Status,", 0) == 0) status = line.substr(line.find(',', 7));
  }
  std::FILE* f = std::fopen(file.string().c_str(), "wb");
  if (f == nullptr) {
    std::perror(file.string().c_str());
    std::exit(1);
  }
  std::fputs(header.c_str(), f);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  const long long utc0 = 1589494245442LL, boot0 = 19637940404074LL;
  for (std::size_t i = 0; i < rows; ++i) {
    const long long ms = utc0 + 10LL * static_cast<long long>(i);
    const long long ns = boot0 + 10000000LL * static_cast<long long>(i);
    std::fprintf(f, "Accel,%lld,%lld,%.7f,%.7f,%.7f\n", ms, ns, 0.3 + noise(rng), 9.8 + noise(rng), 0.2 + noise(rng));
    std::fprintf(f, "Gyro,%lld,%lld,%.7f,%.7f,%.7f\n", ms + 2, ns + 2000000, noise(rng), noise(rng), noise(rng));
    if (i % 2 == 0)
      std::fprintf(f, "Mag,%lld,%lld,%.4f,%.4f,%.4f\n", ms + 4, ns + 4000000, 25.0 + noise(rng), -10.0 + noise(rng),
                   -40.0 + noise(rng));
    if (i % 100 == 0) {
      const double k = static_cast<double>(i / 100);
      for (const char* provider : {"GPS", "FLP"})
        std::fprintf(f, "Fix,%s,%.7f,%.7f,-29.199999,%.6f,3.790092,%.6f,%lld,0.086023,0.000000\n", provider,
                     37.4235845 + 1e-5 * k, -122.0941221 + 1e-5 * k, 10.0 + 0.01 * k, 45.0, ms + 558);
      for (int sv = 0; sv < 30; ++sv) std::fprintf(f, "Raw,%lld%s\n", ms, raw.c_str());
      for (int sv = 0; sv < 14; ++sv) std::fprintf(f, "Status,%lld%s\n", ms, status.c_str());
    }
  }
  std::fclose(f);
}

std::uint64_t size_of(const fs::path& p) {
  if (fs::is_regular_file(p)) return fs::file_size(p);
  std::uint64_t n = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(p))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

/// The child: one conversion; prints "input_bytes seconds imu_samples".
int child(const std::string& mode, const std::string& format, const std::string& in, const std::string& out) {
  if (mode == "noop") {
    std::printf("0 0 0\n");
    return 0;
  }
  const std::optional<io::log_format> f = io::parse_format(format);
  if (!f) return 2;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t input = 0;
  std::size_t imu = 0;
  io::diagnostics sink;
  if (mode == "stream") {
    io::trip_writer w(out, &sink);
    const io::trip_stats s =
        io::stream_log(*f, in, w, sink, [&](std::uint64_t, std::uint64_t total) { input = total; });
    w.close();
    imu = s.imu_samples;
  } else {
    const io::trip_data trip = io::import_log(*f, in, sink);
    io::write_trip(out, trip);
    imu = trip.imu.size();
    input = size_of(in);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%" PRIu64 " %.6f %zu\n", input, seconds, imu);
  return 0;
}

struct run_result {
  bool ok = false;
  double peak_mb = 0.0;
  std::uint64_t input = 0;
  double seconds = 0.0;
  std::size_t imu = 0;
};

/// Runs this program as a child and returns its figures (peak RSS from wait4).
run_result run_child(const std::vector<std::string>& args) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], 1);
    close(fd[0]);
    close(fd[1]);
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  close(fd[1]);
  std::string text;
  char buf[256];
  ssize_t n = 0;
  while ((n = read(fd[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
  close(fd[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  run_result r;
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  r.peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
  std::istringstream s(text);
  s >> r.input >> r.seconds >> r.imu;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 6 && std::string(argv[1]) == "--child") return child(argv[2], argv[3], argv[4], argv[5]);
  if (argc >= 3 && std::string(argv[1]) == "--child") return child(argv[2], "", "", "");
  std::size_t rows = 50000;
  fs::path work;
  bool keep = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rows" && i + 1 < argc) rows = static_cast<std::size_t>(std::strtoull(argv[++i], nullptr, 10));
    else if (a == "--work" && i + 1 < argc) work = argv[++i];
    else if (a == "--keep") keep = true;
    else {
      std::fprintf(stderr, "usage: convert_memory [--rows N] [--work DIR] [--keep]\n");
      return 2;
    }
  }
  if (work.empty()) work = fs::temp_directory_path() / ("autocal_convert_memory_" + std::to_string(getpid()));
  fs::create_directories(work);

  const run_result base = run_child({"--child", "noop"});
  std::printf("process baseline: peak RSS %.1f MB\n\n", base.peak_mb);
  std::printf("%-13s %9s %9s  %-7s %14s %9s %8s\n", "format", "IMU rows", "input MB", "path", "peak RSS MB", "seconds",
              "MB/s");
  struct input {
    const char* format;
    std::size_t rows;
  };
  for (const input in : {input{"sensorlog", rows}, input{"sensorlog", 10 * rows}, input{"sensorlogger", 2 * rows},
                         input{"sensorlogger", 20 * rows}, input{"gnsslogger", rows}, input{"gnsslogger", 10 * rows}}) {
    const std::string format = in.format;
    const fs::path src = work / (format + "_" + std::to_string(in.rows) +
                                 (format == "sensorlog" ? ".csv" : format == "gnsslogger" ? ".txt" : ""));
    if (format == "sensorlog")
      write_sensorlog(src, in.rows);
    else if (format == "gnsslogger")
      write_gnsslogger(src, in.rows);
    else
      write_sensor_logger(src, in.rows);
    for (const char* mode : {"stream", "memory"}) {
      const fs::path out = work / "trip";
      fs::remove_all(out);
      const run_result r = run_child({"--child", mode, in.format, src.string(), out.string()});
      if (!r.ok) {
        std::printf("%-13s %9zu  conversion failed\n", in.format, in.rows);
        continue;
      }
      const double mb = 1e-6 * static_cast<double>(r.input);
      std::printf("%-13s %9zu %9.1f  %-7s %14.1f %9.2f %8.1f\n", in.format, r.imu, mb, mode, r.peak_mb, r.seconds,
                  r.seconds > 0 ? mb / r.seconds : 0.0);
      std::fflush(stdout);
    }
    if (!keep) fs::remove_all(src);
  }
  if (!keep) fs::remove_all(work);
  return 0;
}
