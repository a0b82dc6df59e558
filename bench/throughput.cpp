// throughput: what a calibration costs per sample, whether its memory stays flat in trip
// length, and how fast the trip reader ingests CSV (the road ahead's benchmark targets).
//
//   throughput [--minutes M] [--repeats R] [--seed S] [--work DIR] [--keep]
//
// 1. Cost per sample. One simulated urban drive of M minutes (default 15; modern phone: 100 Hz
//    IMU with gyro and attitude, 1 Hz GNSS) is generated into memory first, so that only the
//    calibrator is timed. Each shipped configuration (paper, paper_float, accurate,
//    accurate_float, gnss_free) then calibrates it R times (default 5); the best run gives
//    ns per IMU sample (all pushes, GNSS fixes and refits included, over the IMU samples) and the
//    share of one core a 100 Hz phone needs. One thread; the machine should be otherwise idle.
// 2. Memory flat in trip length. The heap allocations made while pushing (a global operator new
//    that counts) for a drive of M and of 4 M minutes, and sizeof the calibrator: flat means the
//    same count for both drives, none per sample.
// 3. CSV ingest. The drive is written as a trip directory (imu.csv, gps.csv) and read back
//    with io::stream_trip (the reader `autocal calibrate` uses) R times; the best run gives
//    MB/s of input, with the callbacks doing nothing.
// Nothing is asserted: the figures go into docs/results.md ("Cost and memory").
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <string>
#include <system_error>
#include <vector>

#include "autocal/autocal.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/simulation/simulator.hpp"

namespace ac = autocal;
namespace sim = autocal::simulation;
namespace fs = std::filesystem;

namespace {
std::atomic<std::size_t> allocations{0};
}  // namespace

// Counting allocator for section 2: the plain and the over-aligned forms of operator new.
void* operator new(std::size_t n) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t align = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(align, (std::max<std::size_t>(n, 1) + align - 1) / align * align)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return ::operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

struct drive {
  std::vector<ac::imu_sample> imu;
  std::vector<ac::gps_fix> gps;
};

drive simulate(double minutes, std::uint64_t seed) {
  sim::trip_options o;
  o.seed = seed;
  o.duration = minutes * 60 * ac::units::seconds;
  o.device = sim::modern_phone();
  o.vehicle.kind = sim::scenario::urban;
  o.mount.initial = sim::mount_from_angles(ac::units::degrees(25.0));
  drive d;
  sim::trip_simulator s(o);
  s.run([&](const ac::imu_sample& x) { d.imu.push_back(x); }, [&](const ac::gps_fix& f) { d.gps.push_back(f); },
        [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
  return d;
}

/// Pushes the drive in time order (fixes before the IMU samples of the same time).
template <class Calibrator>
void push_all(Calibrator& cal, const drive& d) {
  std::size_t g = 0;
  for (const ac::imu_sample& s : d.imu) {
    while (g < d.gps.size() && d.gps[g].t.value() <= s.t.value()) cal.push(d.gps[g++]);
    cal.push(s);
  }
  while (g < d.gps.size()) cal.push(d.gps[g++]);
  cal.refit();
}

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point start) {
  return std::chrono::duration<double>(clock_type::now() - start).count();
}

struct cost {
  double best_s = 1e300;
  std::size_t allocations_short = 0, allocations_long = 0, size = 0;
  double yaw_deg = 0;
};

template <class Config>
cost measure(const drive& short_drive, const drive& long_drive, int repeats) {
  cost c;
  c.size = sizeof(ac::calibrator<Config>);
  for (int r = 0; r < repeats; ++r) {
    auto cal = std::make_unique<ac::calibrator<Config>>();
    const clock_type::time_point start = clock_type::now();
    push_all(*cal, short_drive);
    c.best_s = std::min(c.best_s, seconds_since(start));
    c.yaw_deg = ac::units::in_degrees(cal->estimate().yaw);
  }
  for (const drive* d : {&short_drive, &long_drive}) {
    auto cal = std::make_unique<ac::calibrator<Config>>();
    const std::size_t before = allocations.load();
    push_all(*cal, *d);
    (d == &short_drive ? c.allocations_short : c.allocations_long) = allocations.load() - before;
  }
  return c;
}

void print_cost(const char* name, const cost& c, const drive& d) {
  const double ns = c.best_s * 1e9 / static_cast<double>(d.imu.size());
  std::printf("| %-15s | %8.0f | %11.4f %% | %9zu | %11zu | %11zu | %+7.2f |\n", name, ns, ns * 100 / 1e9 * 100,
              c.size, c.allocations_short, c.allocations_long, c.yaw_deg);
}

std::uintmax_t directory_bytes(const fs::path& dir) {
  std::uintmax_t n = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

int usage() {
  std::fprintf(stderr, "usage: throughput [--minutes M] [--repeats R] [--seed S] [--work DIR] [--keep]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 15;
  int repeats = 5;
  std::uint64_t seed = 3000;
  fs::path work;
  bool keep = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    char* end = nullptr;
    if (a == "--keep") {
      keep = true;
    } else if ((a == "--minutes" || a == "--repeats" || a == "--seed" || a == "--work") && (v = value())) {
      if (a == "--work") {
        work = v;
        continue;
      }
      const double x = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(x > 0) || x > 1e6) return usage();
      if (a == "--minutes") minutes = x;
      if (a == "--repeats") repeats = static_cast<int>(x);
      if (a == "--seed") seed = static_cast<std::uint64_t>(x);
    } else {
      return usage();
    }
  }
  if (repeats < 1) return usage();

  const drive d = simulate(minutes, seed);
  const drive d4 = simulate(4 * minutes, seed + 1);
  std::printf("# throughput: %.0f min urban drive (modern phone, %zu IMU samples, %zu fixes), best of %d\n\n",
              minutes, d.imu.size(), d.gps.size(), repeats);
  std::printf("## Cost per sample and memory\n\n");
  std::printf("ns/sample: the calibration's wall time over the IMU samples (fixes and refits included).\n");
  std::printf("core share: of one core at 100 Hz. Allocations: heap allocations while pushing the\n");
  std::printf("%.0f min drive and the %.0f min one (%zu IMU samples).\n\n", minutes, 4 * minutes, d4.imu.size());
  std::printf("| configuration   | ns/sample | core share | sizeof (B) | allocs %3.0f min | allocs %3.0f min | yaw (deg) |\n",
              minutes, 4 * minutes);
  std::printf("|---|---|---|---|---|---|---|\n");
  print_cost("paper", measure<ac::configs::paper>(d, d4, repeats), d);
  print_cost("paper_float", measure<ac::configs::paper_float>(d, d4, repeats), d);
  print_cost("accurate", measure<ac::configs::accurate>(d, d4, repeats), d);
  print_cost("accurate_float", measure<ac::configs::accurate_float>(d, d4, repeats), d);
  print_cost("gnss_free", measure<ac::configs::gnss_free>(d, d4, repeats), d);

  // CSV ingest.
  std::error_code ec;
  const bool own = work.empty();
  if (own) work = fs::temp_directory_path() / ("autocal-throughput-" + std::to_string(seed));
  fs::create_directories(work, ec);
  const fs::path trip = work / "trip";
  try {
    ac::io::write_trip(trip, d4.imu, d4.gps);
    const double mb = static_cast<double>(directory_bytes(trip)) / 1e6;
    double best = 1e300;
    std::size_t rows = 0;
    for (int r = 0; r < repeats; ++r) {
      ac::io::diagnostics sink;
      std::size_t n = 0;
      const clock_type::time_point start = clock_type::now();
      ac::io::stream_trip(
          trip, [&](const ac::imu_sample&) { ++n; }, [&](const ac::gps_fix&) { ++n; },
          [&](const ac::magnetometer_sample&) { ++n; }, sink);
      best = std::min(best, seconds_since(start));
      rows = n;
    }
    std::printf("\n## CSV ingest (io::stream_trip)\n\n");
    std::printf("| input | rows | MB | best s | MB/s |\n|---|---|---|---|---|\n");
    std::printf("| %.0f min trip directory | %zu | %.1f | %.3f | %.0f |\n", 4 * minutes, rows, mb, best, mb / best);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "throughput: %s\n", e.what());
    return 1;
  }
  if (own && !keep) fs::remove_all(work, ec);
  return 0;
}
