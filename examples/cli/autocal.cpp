// autocal: the command-line tool. Reads trip logs, converts the formats phone apps write,
// and prints calibrations (the JSON contract of docs/trip-format.md).
//
//   autocal calibrate TRIP_DIR [--config NAME] [--json] [--pose-out FILE] [--save FILE] [--resume FILE]
//   autocal convert --from FORMAT IN OUT_DIR
//   autocal configs
//   autocal demo [WORK_DIR]
//   autocal figures [OUT_DIR]
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <autocal/autocal.hpp>
#include <autocal/io/calibration_json.hpp>
#include <autocal/io/comma2k19.hpp>
#include <autocal/io/trip.hpp>
#include <autocal/pose.hpp>

#include "commands.hpp"
#include "experiment.hpp"
#include "simulate.hpp"
#include "figures.hpp"

namespace ac = autocal;
namespace fs = std::filesystem;

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage:\n"
               "  autocal calibrate TRIP_DIR [--config NAME] [--json] [--pose-out FILE]\n"
               "                    [--resume FILE] [--save FILE]\n"
               "                                              start from a saved calibration (checked:\n"
               "                                              has the phone moved?), save this one\n"
               "  autocal convert [--from FORMAT] IN OUT_DIR (formats: %s; detected when unambiguous)\n"
               "  autocal configs                             list the configurations\n"
               "  autocal demo [WORK_DIR]                     convert and calibrate the bundled\n"
               "                                              comma2k19 drive\n"
               "  autocal simulate OUT_DIR [knobs]            a simulated drive as a trip directory and\n"
               "                                              its truth (autocal simulate --help)\n"
               "  autocal experiment [--drives N] [--minutes M] [--paper-size] [--no-sweep]\n"
               "                     [--no-scenarios] [--threads T] [--seed S] [--converge-sigma DEG]\n"
               "                                              the paper's Table I on simulated drives\n"
               "  autocal figures [OUT_DIR]                   the paper's Figs. 4, 7, 8, 10 (PNG via gnuplot;\n"
               "                                              default OUT_DIR docs/img)\n",
               cli::format_names().c_str());
}

int cmd_calibrate(int argc, char** argv) {
  cli::calibrate_options o;
  for (int i = 0; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--json") o.json = true;
    else if (a == "--config" && i + 1 < argc) o.config = argv[++i];
    else if (a == "--pose-out" && i + 1 < argc) o.pose_out = argv[++i];
    else if (a == "--save" && i + 1 < argc) o.save = argv[++i];
    else if (a == "--resume" && i + 1 < argc) o.resume = argv[++i];
    else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "autocal calibrate: unknown option '%s'\n", argv[i]);
      return 2;
    } else if (o.trip_dir.empty()) o.trip_dir = argv[i];
    else {
      std::fprintf(stderr, "autocal calibrate: unexpected argument '%s'\n", argv[i]);
      return 2;
    }
  }
  if (o.trip_dir.empty()) {
    usage(stderr);
    return 2;
  }
  return cli::calibrate(o);
}

int cmd_convert(int argc, char** argv) {
  std::string from;
  std::vector<std::string> positional;
  for (int i = 0; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--from" && i + 1 < argc) from = argv[++i];
    else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "autocal convert: unknown option '%s'\n", argv[i]);
      return 2;
    } else positional.emplace_back(a);
  }
  if (positional.size() != 2) {
    usage(stderr);
    return 2;
  }
  return cli::convert(from, positional[0], positional[1]);
}

int cmd_demo(int argc, char** argv) {
  const fs::path work = argc > 0 ? fs::path(argv[0]) : fs::path("autocal-demo");
  const fs::path segment = cli::bundled_comma2k19();
  if (segment.empty()) {
    std::fprintf(stderr, "autocal demo: the bundled comma2k19 segment was not found\n");
    return 1;
  }
  const fs::path trip = work / "comma2k19-trip";
  std::printf("$ autocal convert --from comma2k19 %s %s\n", segment.c_str(), trip.c_str());
  if (int rc = cli::convert("comma2k19", segment.string(), trip.string())) return rc;
  cli::calibrate_options o;
  o.trip_dir = trip.string();
  std::printf("\n$ autocal calibrate %s\n", trip.c_str());
  if (int rc = cli::calibrate(o)) return rc;
  o.json = true;
  o.pose_out = (work / "pose.csv").string();
  std::printf("\n$ autocal calibrate %s --json --pose-out %s\n", trip.c_str(), o.pose_out.c_str());
  const int rc = cli::calibrate(o);
  std::printf("\nknown answer (comma2k19 README, from the fused ground-truth pose): the direction\n"
              "of travel sits 0.82 deg in yaw (to the right) and 3.77 deg in pitch (up) from the\n"
              "device's forward axis, i.e. mount yaw +0.82 deg, pitch +3.77 deg here.\n");
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string_view command = argv[1];
  try {
    if (command == "calibrate") return cmd_calibrate(argc - 2, argv + 2);
    if (command == "convert") return cmd_convert(argc - 2, argv + 2);
    if (command == "demo") return cmd_demo(argc - 2, argv + 2);
    if (command == "simulate") return cli::simulate(argc - 2, argv + 2);
    if (command == "experiment") {
      cli::experiment_options o;
      for (int i = 2; i < argc; ++i) {
        const std::string_view a = argv[i];
        int n = 0;
        if (a == "--drives" && i + 1 < argc) {
          if (!cli::parse_option("experiment", a, argv[++i], n, 1, 1000000)) return 2;
          o.drives = n;
        } else if (a == "--minutes" && i + 1 < argc) {
          if (!cli::parse_option("experiment", a, argv[++i], o.minutes)) return 2;
        } else if (a == "--threads" && i + 1 < argc) {
          if (!cli::parse_option("experiment", a, argv[++i], n, 0, 4096)) return 2;
          o.threads = static_cast<unsigned>(n);
        } else if (a == "--seed" && i + 1 < argc) {
          std::uint64_t seed = 0;
          if (!cli::parse_option("experiment", a, argv[++i], seed)) return 2;
          o.seed = seed;
        } else if (a == "--converge-sigma" && i + 1 < argc) {
          // Up to the diverge threshold: above it the flag would fall as soon as it rose.
          const double diverge = autocal::units::in_degrees(
              autocal::calibrator<autocal::configs::accurate>::default_settings().estimator.primary.diverge_sigma);
          double deg = 0;
          if (!cli::parse_option("experiment", a, argv[++i], deg)) return 2;
          if (!(deg > 0) || deg > diverge) {
            std::fprintf(stderr,
                         "autocal experiment: --converge-sigma must be above 0 and at most the diverge sigma, %g "
                         "(deg), found %s\n",
                         diverge, argv[i]);
            return 2;
          }
          o.converge_sigma_deg = deg;
        } else if (a == "--paper-size") { o.drives = 1; o.minutes = 120; }
        else if (a == "--no-sweep") o.sweep = false;
        else if (a == "--no-scenarios") o.scenarios = false;
        else {
          std::fprintf(stderr, "autocal experiment: unknown option '%s'\n", argv[i]);
          return 2;
        }
      }
      if (o.drives < 1 || !(o.minutes > 0)) {
        std::fprintf(stderr, "autocal experiment: --drives and --minutes must be positive\n");
        return 2;
      }
      return cli::experiment(o);
    }
    if (command == "figures") return cli::figures(argc > 2 ? argv[2] : "docs/img");
    if (command == "configs") {
      cli::list_configs();
      return 0;
    }
    if (command == "-h" || command == "--help" || command == "help") {
      usage(stdout);
      return 0;
    }
    std::fprintf(stderr, "autocal: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
  } catch (const ac::io::io_error& e) {
    std::fprintf(stderr, "autocal: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "autocal: error: %s\n", e.what());
    return 1;
  }
}
