// The autocal tool on bad input: every case gets a clear message naming file, line and column
// with a non-zero exit, or a counted rejection with a warning; never a crash.
#include "catch.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "autocal/io/detail/json_reader.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/persistence.hpp"
#include "autocal/simulation/noiseless_drive.hpp"

#ifdef AUTOCAL_TOOL_PATH

namespace fs = std::filesystem;

namespace {
struct result {
  int exit_code = -1;
  std::string out, err;
};

/// This process's scratch root, removed when the process ends (each ctest case is a process).
const fs::path& scratch_root() {
  struct root {
    fs::path path = fs::temp_directory_path() / ("autocal_cli_test_" + std::to_string(::getpid()));
    ~root() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const root r;
  return r.path;
}

fs::path scratch(const std::string& name) {
  const fs::path p = scratch_root() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

result run(const std::string& args) {
  const fs::path dir = scratch("_run");
  const std::string cmd = std::string(AUTOCAL_TOOL_PATH) + " " + args + " >" + (dir / "out").string() +
                          " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  return r;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// A good trip (noiseless drive) to corrupt.
fs::path good_trip(const std::string& name, double duration = 120) {
  autocal::simulation::noiseless_drive_options o;
  o.duration_s = duration;
  o.mount = autocal::mount_rotation(autocal::euler_zyx<double>{0.3, 0, 0});
  const autocal::simulation::drive_log log = autocal::simulation::make_noiseless_drive(o);
  const fs::path dir = scratch(name);
  autocal::io::write_trip(dir, log.imu, log.gps, {});
  return dir;
}

bool crashed(const result& r) { return r.exit_code >= 128; }

/// A file's lines (without their newlines), to corrupt some and write them back.
std::vector<std::string> lines_of(const fs::path& file) {
  std::vector<std::string> lines;
  std::stringstream ss(slurp(file));
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  return lines;
}
void write_lines(const fs::path& file, const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  write(file, text);
}
}  // namespace

TEST_CASE("tool: a good trip gives the JSON contract", "[cli]") {
  const fs::path trip = good_trip("good");
  const result r = run("calibrate " + trip.string() + " --json --pose-out " + (trip / "pose.csv").string());
  REQUIRE(r.exit_code == 0);
  for (const char* key : {"\"mount\"", "\"converged\":true", "\"quaternion_vs\"", "\"forward_axis_phone\"",
                          "\"up_axis_phone\"", "\"yaw_deg\"", "\"pitch_deg\"", "\"roll_deg\"",
                          "\"reference_mount\"", "\"sigma_yaw_deg\"", "\"converged_after_s\"", "\"trip\"",
                          "\"imu_samples\"", "\"gps_fixes\"", "\"duration_s\"", "\"rejected_rows\":0",
                          "\"warnings\""})
    CHECK(r.out.find(key) != std::string::npos);
  CHECK(r.out.find("\"best_guess_sigma_yaw_deg\":") != std::string::npos);  // autocal's extensions
  CHECK(r.out.find("\"yaw_estimated\":true") != std::string::npos);
  const std::string pose = slurp(trip / "pose.csv");
  CHECK(pose.rfind("t,lat,lon,alt,qw,qx,qy,qz\n", 0) == 0);
  // One row per GNSS fix with a heading once converged, 8 fields each.
  std::stringstream rows(pose);
  std::string row;
  std::getline(rows, row);
  std::size_t n = 0;
  while (std::getline(rows, row)) {
    ++n;
    CHECK(std::count(row.begin(), row.end(), ',') == 7);
  }
  CHECK(n > 10);
}

TEST_CASE("tool: unreadable input exits non-zero naming file, line and column", "[cli]") {
  SECTION("no such directory") {
    const result r = run("calibrate /nonexistent/trip");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("/nonexistent/trip") != std::string::npos);
  }
  SECTION("no imu.csv") {
    const fs::path dir = scratch("no_imu");
    const result r = run("calibrate " + dir.string());
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv") != std::string::npos);
  }
  SECTION("empty imu.csv") {
    const fs::path dir = scratch("empty");
    write(dir / "imu.csv", "");
    const result r = run("calibrate " + dir.string());
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv") != std::string::npos);
  }
  SECTION("a required column is missing") {
    const fs::path dir = scratch("missing_column");
    write(dir / "imu.csv", "t,ax,ay\n0,1,2\n");
    const result r = run("calibrate " + dir.string());
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv:1:") != std::string::npos);
    CHECK(r.err.find("az") != std::string::npos);
  }
  SECTION("a mislabelled file: gps.csv content in imu.csv") {
    const fs::path dir = scratch("mislabelled");
    write(dir / "imu.csv", "t,lat,lon,speed\n0,40.1,-3.2,5\n");
    const result r = run("calibrate " + dir.string());
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv:1:") != std::string::npos);
  }
  SECTION("binary junk") {
    const fs::path dir = scratch("binary");
    std::string junk;
    for (int i = 0; i < 5000; ++i) junk += static_cast<char>((i * 7919) % 256);
    write(dir / "imu.csv", junk);
    const result r = run("calibrate " + dir.string());
    CHECK_FALSE(crashed(r));
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv") != std::string::npos);
  }
}

TEST_CASE("tool: isolated bad rows are counted and warned about", "[cli]") {
  const fs::path trip = good_trip("bad_rows");
  // Row 3: NaN; row 5: time going backwards; a truncated last line.
  std::vector<std::string> lines = lines_of(trip / "imu.csv");
  lines[3] = "0.1,nan,0,9.8";
  lines[5] = "-5," + lines[5].substr(lines[5].find(',') + 1);
  lines.back() = lines.back().substr(0, lines.back().size() / 2);
  write_lines(trip / "imu.csv", lines);
  const result r = run("calibrate " + trip.string() + " --json");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"rejected_rows\":0") == std::string::npos);
  CHECK(r.out.find("imu.csv:4:") != std::string::npos);  // the NaN row named in a warning
  CHECK(r.out.find("imu.csv:6:") != std::string::npos);  // the time going backwards
}

TEST_CASE("tool: samples the calibrator rejects are counted and warned about", "[cli]") {
  // Rows the reader accepts (finite, below its 1000 m/s^2 bound) that the calibrator does not:
  // a one-sample glitch of 60 m/s^2 on each axis (row 201) and 500 m/s^2, beyond 32 g (row 401).
  const fs::path trip = good_trip("glitches");
  std::vector<std::string> lines = lines_of(trip / "imu.csv");
  REQUIRE(lines.size() > 401);
  auto with_force = [](const std::string& line, const std::string& force) {
    std::size_t comma = line.find(',');
    for (int i = 0; i < 3; ++i) comma = line.find(',', comma + 1);
    return line.substr(0, line.find(',') + 1) + force + (comma == std::string::npos ? "" : line.substr(comma));
  };
  lines[200] = with_force(lines[200], "60,60,60");
  lines[400] = with_force(lines[400], "500,0,9.8");
  write_lines(trip / "imu.csv", lines);
  const result r = run("calibrate " + trip.string() + " --json");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"rejected_rows\":0") != std::string::npos);
  CHECK(r.out.find("\"rejected_spike\":1") != std::string::npos);
  CHECK(r.out.find("\"rejected_out_of_range\":1") != std::string::npos);
  CHECK(r.out.find("1 IMU samples rejected as glitches") != std::string::npos);
  CHECK(r.out.find("1 IMU samples rejected beyond the calibrator's bounds") != std::string::npos);
}

namespace {
/// The member `key` of `object` as a number (0 when absent: a failed CHECK names it).
double number_of(const autocal::io::detail::json_value& object, std::string_view key) {
  const autocal::io::detail::json_value* v = object.find(key);
  return v && v->is(autocal::io::detail::json_type::number) ? v->number : 0.0;
}
}  // namespace

TEST_CASE("tool: the JSON accounts for every sample and reports remounts", "[cli][remount]") {
  // A simulated 10-minute drive, the phone picked up at 300 s and put back 4 s later turned by
  // 40 deg (the simulator's default handling): one remount, once the phone settled at 304 s.
  const fs::path trip = scratch("remount_trip");
  const result sim = run("simulate " + trip.string() +
                         " --minutes 10 --seed 31 --remount-at 300 --remount-yaw 40");
  REQUIRE(sim.exit_code == 0);
  const result r = run("calibrate " + trip.string() + " --json");
  REQUIRE(r.exit_code == 0);
  const autocal::io::detail::json_value doc = autocal::io::detail::json_parser(r.out, "stdout").parse();
  const autocal::io::detail::json_value* mount = doc.find("mount");
  const autocal::io::detail::json_value* samples = doc.find("samples");
  const autocal::io::detail::json_value* remounts = doc.find("remounts");
  REQUIRE(mount);
  REQUIRE(samples);
  REQUIRE(remounts);
  // Every IMU sample lands in exactly one bucket.
  const double imu = number_of(*samples, "imu_samples");
  CHECK(imu == number_of(*doc.find("trip"), "imu_samples"));
  CHECK(imu == number_of(*samples, "passed_gate") + number_of(*samples, "gated_out") +
                   number_of(*samples, "rejected_time_order") + number_of(*samples, "rejected_non_finite") +
                   number_of(*samples, "rejected_out_of_range") + number_of(*samples, "rejected_spike") +
                   number_of(*samples, "rejected_no_attitude") + number_of(*samples, "discontinuities"));
  CHECK(number_of(*samples, "gps_fixes") == number_of(*doc.find("trip"), "gps_fixes"));
  CHECK(mount->find("progress"));
  CHECK(mount->find("events"));
  // The remount, within 10 s of the phone settling, found from the handling.
  REQUIRE(remounts->is(autocal::io::detail::json_type::array));
  REQUIRE(remounts->items.size() == 1);
  CHECK(number_of(*mount, "remounts") == 1);
  const autocal::io::detail::json_value& m = remounts->items[0];
  CHECK(number_of(m, "after_s") >= 304);
  CHECK(number_of(m, "after_s") <= 314);
  REQUIRE(m.find("cause"));
  CHECK(m.find("cause")->text == "handling");
  REQUIRE(m.find("carry"));
  CHECK((m.find("carry")->text == "carried" || m.find("carry")->text == "rejected" ||
         m.find("carry")->text == "none"));
  // The human-readable report says so too.
  const result text = run("calibrate " + trip.string());
  CHECK(text.out.find("remount         at ") != std::string::npos);
}

TEST_CASE("tool: too little information is a warning, not an error", "[cli]") {
  SECTION("a GPS file with no fix") {
    const fs::path trip = good_trip("no_fix");
    write(trip / "gps.csv", "t,lat,lon,speed\n");
    const result r = run("calibrate " + trip.string() + " --json");
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("no GNSS fix") != std::string::npos);
  }
  SECTION("a trip with no driving") {
    autocal::simulation::noiseless_drive_options o;
    o.duration_s = 60;
    o.accelerate_peak = 0;  // parked with the engine on
    const autocal::simulation::drive_log log = autocal::simulation::make_noiseless_drive(o);
    const fs::path dir = scratch("parked");
    autocal::io::write_trip(dir, log.imu, log.gps, {});
    const result r = run("calibrate " + dir.string() + " --json");
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("\"converged\":false") != std::string::npos);
    CHECK(r.out.find("\"yaw_estimated\":false") != std::string::npos);  // parked: only the tilt
    CHECK(r.out.find("not converged") != std::string::npos);
  }
  SECTION("a gap of minutes") {
    const fs::path trip = good_trip("gap");
    std::string imu = slurp(trip / "imu.csv");
    imu += "900,0,0,9.80665\n901,0,0,9.80665\n";
    write(trip / "imu.csv", imu);
    const result r = run("calibrate " + trip.string() + " --json");
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("gap") != std::string::npos);
  }
}

TEST_CASE("tool: wrong usage exits with 2", "[cli]") {
  CHECK(run("").exit_code == 2);
  CHECK(run("frobnicate").exit_code == 2);
  CHECK(run("calibrate").exit_code == 2);
  CHECK(run("calibrate x --config nonsense").exit_code == 2);
  CHECK(run("convert --from nonsense a b").exit_code == 2);
  // Durations and rates the simulator cannot honour are usage errors, not undefined behaviour
  // (found by the sanitizer build: a double converted to an integer out of range).
  const std::string out = scratch("bad_sim").string();
  for (const char* knobs : {"--minutes inf", "--minutes 1e300", "--minutes -3", "--minutes 1 --gps-rate -5",
                            "--minutes 1 --gps-rate nan"}) {
    const result r = run("simulate " + out + " " + knobs);
    CHECK(r.exit_code == 2);
    CHECK_FALSE(crashed(r));
  }
  CHECK(run("configs").exit_code == 0);
}

namespace {
/// A noiseless trip with the given mount and heading (the phone feels the same drive whatever
/// the heading).
fs::path mount_trip(const std::string& name, const Eigen::Matrix3d& mount, double heading_deg) {
  autocal::simulation::noiseless_drive_options o;
  o.duration_s = 120;
  o.mount = mount;
  o.heading_deg = heading_deg;
  o.stop_s = 6;
  const autocal::simulation::drive_log log = autocal::simulation::make_noiseless_drive(o);
  const fs::path dir = scratch(name);
  autocal::io::write_trip(dir, log.imu, log.gps, {});
  return dir;
}
/// 1-based line:column of the first `token` in `text`.
std::string position_of(const std::string& text, const std::string& token) {
  const std::size_t at = text.find(token);
  REQUIRE(at != std::string::npos);
  const std::size_t line = static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')) + 1;
  const std::size_t start = text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at) + 1;
  return std::to_string(line) + ":" + std::to_string(at - start + 1);
}
}  // namespace

TEST_CASE("tool: --save, then --resume on the next drive", "[cli][persistence]") {
  const Eigen::Matrix3d mount = autocal::mount_rotation(autocal::euler_zyx<double>{0.3, 0.02, -0.01});
  const fs::path a = mount_trip("persist_a", mount, 30);
  const fs::path state = scratch("persist_state") / "mount.json";
  const result first = run("calibrate " + a.string() + " --json --save " + state.string());
  REQUIRE(first.exit_code == 0);
  CHECK(first.out.find("\"converged\":true") != std::string::npos);
  CHECK(first.out.find("\"resume\"") == std::string::npos);  // not resumed: no resume object
  const autocal::saved_calibration saved = autocal::persistence::read_saved_calibration(state.string());
  CHECK(saved.configuration == "accurate");
  CHECK(saved.status == autocal::calibration_status::converged);
  CHECK(saved.drives == 1);
  CHECK(saved.saved_at_unix_time.has_value());
  CHECK(autocal::rotation_angle_between(Eigen::Matrix3d(saved.rotation_vs.toRotationMatrix()), mount) < 1e-3);

  SECTION("the same mount on another drive: accepted, combined, saved again over the same file") {
    const fs::path b = mount_trip("persist_b", mount, 200);
    const result r = run("calibrate " + b.string() + " --json --resume " + state.string() + " --save " + state.string());
    REQUIRE(r.exit_code == 0);
    CAPTURE(r.out);
    for (const char* key : {"\"resume\":{\"verdict\":\"accepted\"", "\"reason\":null", "\"reported\":\"combined\"",
                            "\"up_checked\":true", "\"yaw_checked\":true", "\"saved_drives\":1", "\"chained\":false",
                            "\"converged\":true", "\"trip\"", "\"warnings\""})
      CHECK(r.out.find(key) != std::string::npos);
    const autocal::saved_calibration again = autocal::persistence::read_saved_calibration(state.string());
    CHECK(again.drives == 2);
    CHECK(again.events > saved.events);
    // Text output says so too.
    const result text = run("calibrate " + b.string() + " --resume " + state.string());
    REQUIRE(text.exit_code == 0);
    CHECK(text.out.find("resumed         accepted") != std::string::npos);
  }
  SECTION("the phone tilted: rejected by the up check, the live estimate reported") {
    const fs::path c = mount_trip("persist_c", autocal::rot_y(10 * autocal::pi_v<double> / 180) * mount, 30);
    const result r = run("calibrate " + c.string() + " --json --resume " + state.string());
    REQUIRE(r.exit_code == 0);
    CAPTURE(r.out);
    CHECK(r.out.find("\"verdict\":\"rejected\"") != std::string::npos);
    CHECK(r.out.find("\"reason\":\"up_direction_changed\"") != std::string::npos);
    CHECK(r.out.find("\"reported\":\"live\"") != std::string::npos);
    CHECK(r.out.find("saved calibration dropped: phone moved: up direction changed by") != std::string::npos);
  }
  SECTION("another configuration resuming it: a warning") {
    const result r = run("calibrate " + a.string() + " --json --config general --resume " + state.string());
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("saved with configuration 'accurate', resumed with 'general'") != std::string::npos);
  }
}

TEST_CASE("tool: one-minute drives chained through --resume and --save", "[cli][persistence][chain]") {
  // Three simulated one-minute drives of one phone in its holder (yaw 15 deg), each resumed
  // from the state file the last one wrote: the tool path of resume_parameters::chain
  // (tests/test_persistence.cpp measures what it is worth).
  const fs::path state = scratch("chain_state") / "mount.json";
  std::vector<double> sigmas;
  for (int k = 0; k < 3; ++k) {
    const fs::path trip = scratch("chain_trip_" + std::to_string(k));
    REQUIRE(run("simulate " + trip.string() + " --minutes 1 --yaw 15 --seed " + std::to_string(71 + k)).exit_code == 0);
    const std::string resume = k > 0 ? " --resume " + state.string() : "";
    const result r = run("calibrate " + trip.string() + " --json" + resume + " --save " + state.string());
    REQUIRE(r.exit_code == 0);
    CAPTURE(k, r.out);
    const autocal::saved_calibration saved = autocal::persistence::read_saved_calibration(state.string());
    // Converged or not, the record keeps the yaw's sigma for the next drive to add to.
    REQUIRE(saved.yaw_sigma);
    sigmas.push_back(saved.yaw_sigma->value());
    if (k == 0) {
      CHECK(r.out.find("\"resume\"") == std::string::npos);
      continue;
    }
    // Each drive agreed with the chain so far and was combined with it before the live estimate
    // was sure by itself (the verdict waits for that).
    CHECK(r.out.find("\"reported\":\"combined\"") != std::string::npos);
    CHECK(r.out.find("\"verdict\":\"pending\"") != std::string::npos);
    CHECK(r.out.find("\"chained\":true") != std::string::npos);
    CHECK(saved.drives == static_cast<std::size_t>(k + 1));
    // The combination is surer than the record it started from.
    CHECK(sigmas[static_cast<std::size_t>(k)] < sigmas[static_cast<std::size_t>(k - 1)]);
  }
}

TEST_CASE("tool: a bad state file exits non-zero naming file, line and column", "[cli][persistence]") {
  const fs::path trip = good_trip("persist_bad");
  const fs::path dir = scratch("persist_bad_state");
  autocal::saved_calibration s;
  s.yaw_sigma = autocal::units::degrees(0.5);
  s.up_phone = Eigen::Vector3d(1, 0, 0);
  s.rotation_vs = Eigen::Quaterniond(autocal::reference_rotation<double>(autocal::reference_mount::landscape));
  const std::string good = autocal::persistence::to_json(s);
  struct bad {
    std::string label, text, token, message;
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    REQUIRE(t.find(from) != std::string::npos);
    return t.replace(t.find(from), from.size(), to);
  };
  // Cut after a member's comma: the next key is missing at the end of the text.
  const std::string truncated = good.substr(0, good.find("\"reference_mount\""));
  const std::size_t last_newline = truncated.rfind('\n');
  const std::string end_of_truncated =
      std::to_string(std::count(truncated.begin(), truncated.end(), '\n') + 1) + ":" +
      std::to_string(truncated.size() - last_newline);
  for (const bad& b : {bad{"NaN", replaced("\"events\": 0", "\"events\": NaN"), "NaN", "not a JSON number"},
                       bad{"wrong version", replaced("\"version\": 1", "\"version\": 2"), "2,", "unsupported version 2"},
                       bad{"truncated", truncated, "", "end of file"},
                       bad{"not JSON", "t,ax,ay,az\n0,0,0,9.8\n", "t", "unexpected word"}}) {
    CAPTURE(b.label, b.text);
    const fs::path file = dir / "state.json";
    write(file, b.text);
    const result r = run("calibrate " + trip.string() + " --json --resume " + file.string());
    CAPTURE(r.err);
    CHECK_FALSE(crashed(r));
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());  // nothing calibrated, nothing printed
    const std::string where = b.token.empty() ? end_of_truncated : position_of(b.text, b.token);
    CHECK(r.err.find(file.string() + ":" + where + ": ") != std::string::npos);
    CHECK(r.err.find(b.message) != std::string::npos);
  }
  SECTION("a missing state file, an unwritable save path") {
    const result missing = run("calibrate " + trip.string() + " --resume " + (dir / "none.json").string());
    CHECK(missing.exit_code == 1);
    CHECK(missing.err.find((dir / "none.json").string()) != std::string::npos);
    const result unwritable = run("calibrate " + trip.string() + " --save /nonexistent/dir/mount.json");
    CHECK(unwritable.exit_code == 1);
    CHECK(unwritable.err.find("/nonexistent/dir/mount.json") != std::string::npos);
  }
  SECTION("an option without its file") {
    CHECK(run("calibrate " + trip.string() + " --resume").exit_code == 2);
    CHECK(run("calibrate " + trip.string() + " --save").exit_code == 2);
  }
}

TEST_CASE("tool: numeric options are parsed strictly, a bad value is a usage error naming it", "[cli]") {
  const std::string out = scratch("strict_sim").string();
  struct bad {
    const char* args;
    const char* option;
    const char* value;
  };
  for (const bad& b : {bad{"--yaw abc", "--yaw", "'abc'"}, bad{"--minutes 5x", "--minutes", "'5x'"},
                       bad{"--minutes 1 --pitch 1,5", "--pitch", "'1,5'"},
                       bad{"--minutes 1 --gps-rate 0x10", "--gps-rate", "'0x10'"},
                       bad{"--minutes 1 --seed -1", "--seed", "'-1'"}, bad{"--minutes 1 --seed 7a", "--seed", "'7a'"},
                       bad{"--minutes 1 --accel-bias ''", "--accel-bias", "''"},
                       bad{"--minutes 1 --remount-at nan", "--remount-at", "'nan'"}}) {
    INFO(b.args);
    const result r = run("simulate " + out + " " + b.args);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(b.option) != std::string::npos);
    CHECK(r.err.find(b.value) != std::string::npos);
  }
  const result missing = run("simulate " + out + " --yaw");
  CHECK(missing.exit_code == 2);
  CHECK(missing.err.find("'--yaw'") != std::string::npos);
  CHECK(missing.err.find("value is missing") != std::string::npos);
  for (const char* args : {"--minutes abc", "--drives 2x", "--drives 0", "--threads -1", "--seed x",
                           "--converge-sigma x", "--converge-sigma 0", "--converge-sigma 2.5", "--converge-sigma nan"}) {
    INFO(args);
    const result r = run(std::string("experiment ") + args);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(std::string(args).substr(0, std::string(args).find(' '))) != std::string::npos);
  }
  // A good --converge-sigma reaches the run and says so; without it the default runs silently.
  // On the same 2-minute drives a looser flag converges more of them by the target's moment
  // (the convergence table's accurate row, "converged within 2 deg by max(60 s, 3rd event)").
  const result looser = run("experiment --converge-sigma 2 --drives 1 --minutes 2 --no-scenarios");
  REQUIRE(looser.exit_code == 0);
  CHECK(looser.out.find("converged at a yaw sigma of 2.00 deg") != std::string::npos);
  const result plain = run("experiment --drives 1 --minutes 2 --no-scenarios");
  REQUIRE(plain.exit_code == 0);
  CHECK(plain.out.find("converged at a yaw sigma") == std::string::npos);
  const auto converged_by_target = [](const std::string& out) {
    const std::size_t row = out.find("| accurate | ", out.find("## Convergence"));
    if (row == std::string::npos) return -1;
    std::size_t at = row;  // the row's first '|'; the count follows its sixth
    for (int bar = 0; bar < 5 && at != std::string::npos; ++bar) at = out.find('|', at + 1);
    return at == std::string::npos ? -1 : std::atoi(out.c_str() + at + 1);
  };
  const int loose_count = converged_by_target(looser.out), plain_count = converged_by_target(plain.out);
  INFO("converged by the target: " << plain_count << " at the default, " << loose_count << " at 2 deg");
  REQUIRE(plain_count >= 0);
  CHECK(loose_count > plain_count);
  // A good value still parses: the yaw reaches the truth the simulator writes.
  const result ok = run("simulate " + out + " --minutes 0.2 --yaw 12.5 --seed 3 --phone-seed 41");
  REQUIRE(ok.exit_code == 0);
  const autocal::io::detail::json_value truth =
      autocal::io::detail::json_parser(slurp(fs::path(out) / "truth.json"), "truth.json").parse();
  const autocal::io::detail::json_value* mounts = truth.find("mounts");
  REQUIRE(mounts);
  REQUIRE(mounts->is(autocal::io::detail::json_type::array));
  REQUIRE(!mounts->items.empty());
  CHECK(number_of(mounts->items[0], "yaw_deg") == 12.5);
  CHECK(number_of(truth, "duration_s") == Approx(12.0));
  CHECK(number_of(truth, "seed") == 3);
  CHECK(number_of(truth, "phone_seed") == 41);
  const result bad_phone = run("simulate " + out + " --phone-seed x1");
  CHECK(bad_phone.exit_code == 2);
  CHECK(bad_phone.err.find("--phone-seed") != std::string::npos);

  // The example program paper_configuration (beside the tool) uses the same strict parser.
  const fs::path paper = fs::path(AUTOCAL_TOOL_PATH).parent_path() / "paper_configuration";
  if (fs::exists(paper)) {
    for (const char* args : {"--yaw abc", "--minutes 1e999", "--yaw", "--minutes -1", "--yaw 5 --frob 1"}) {
      INFO(args);
      const fs::path dir = scratch("_paper");
      const int status = std::system((paper.string() + " " + args + " >" + (dir / "out").string() + " 2>" +
                                      (dir / "err").string()).c_str());
      CHECK(WIFEXITED(status));
      CHECK(WEXITSTATUS(status) == 2);
      CHECK_FALSE(slurp(dir / "err").empty());
    }
    const fs::path dir = scratch("_paper");
    (void)std::system((paper.string() + " --yaw abc 2>" + (dir / "err").string()).c_str());
    CHECK(slurp(dir / "err").find("--yaw: 'abc'") != std::string::npos);
  } else {
    WARN("paper_configuration not built: its option parsing is not checked here");
  }
}

TEST_CASE("tool: input-handling weaknesses found by the fuzz pass stay fixed", "[cli]") {
  SECTION("one absurd GNSS time loses that fix only, and the trip still calibrates") {
    const fs::path trip = good_trip("gnss_outlier");
    const result before = run("calibrate " + trip.string() + " --json");
    REQUIRE(before.exit_code == 0);
    std::vector<std::string> lines = lines_of(trip / "gps.csv");
    REQUIRE(lines.size() > 20);
    lines[10] = "1e308" + lines[10].substr(lines[10].find(','));
    write_lines(trip / "gps.csv", lines);
    const result r = run("calibrate " + trip.string() + " --json");
    REQUIRE(r.exit_code == 0);
    const autocal::io::detail::json_value doc = autocal::io::detail::json_parser(r.out, "stdout").parse();
    const autocal::io::detail::json_value b = autocal::io::detail::json_parser(before.out, "stdout").parse();
    CHECK(number_of(*doc.find("trip"), "gps_fixes") == number_of(*b.find("trip"), "gps_fixes") - 1);
    CHECK(number_of(*doc.find("trip"), "rejected_rows") == 1);
    CHECK(r.out.find("gps.csv:11:1:") != std::string::npos);
    CHECK(r.out.find("\"converged\":true") != std::string::npos);
  }
  SECTION("an absurd acceleration is a counted rejection, not a silent non-convergence") {
    const fs::path trip = good_trip("absurd_accel");
    std::vector<std::string> lines = lines_of(trip / "imu.csv");
    REQUIRE(lines.size() > 500);
    const std::size_t c = lines[400].find(',');
    lines[400] = lines[400].substr(0, c) + ",1e300" + lines[400].substr(lines[400].find(',', c + 1));
    write_lines(trip / "imu.csv", lines);
    const result r = run("calibrate " + trip.string() + " --json");
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("\"rejected_rows\":1") != std::string::npos);
    CHECK(r.out.find("imu.csv:401:") != std::string::npos);
    CHECK(r.out.find("not physical") != std::string::npos);
    CHECK(r.out.find("\"converged\":true") != std::string::npos);
  }
  SECTION("imu.csv that is a directory names the reason") {
    const fs::path dir = scratch("imu_is_dir");
    fs::create_directories(dir / "imu.csv");
    const result r = run("calibrate " + dir.string());
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("imu.csv") != std::string::npos);
    CHECK(r.err.find("Is a directory") != std::string::npos);
  }
  SECTION("a trip with CR-only line ends calibrates as the LF one") {
    const fs::path trip = good_trip("mac_line_ends");
    const result want = run("calibrate " + trip.string() + " --json");
    REQUIRE(want.exit_code == 0);
    for (const char* f : {"imu.csv", "gps.csv"}) {
      std::string text = slurp(trip / f);
      std::replace(text.begin(), text.end(), '\n', '\r');
      write(trip / f, text);
    }
    const result got = run("calibrate " + trip.string() + " --json");
    REQUIRE(got.exit_code == 0);
    CHECK(got.out == want.out);
  }
}

#else
TEST_CASE("tool tests need the examples (AUTOCAL_BUILD_EXAMPLES)", "[cli]") { SUCCEED(); }
#endif
