# Benchmarks and realism checks. Hooked into the build by the top-level CMakeLists.txt with
# add_subdirectory(bench); they read data from the source tree (examples/data).
#
#   realism [SEGMENT_DIR] [--plot DIR] [--seed N] [--seeds K] [--duration S]
#     compares the trip simulator's modern-phone profile with the bundled comma2k19 segment
#     (docs/simulator.md); `--plot docs/img` regenerates the figure with gnuplot.
add_executable(realism realism.cpp)
target_link_libraries(realism PRIVATE autocal::autocal)
target_compile_definitions(realism PRIVATE "AUTOCAL_SOURCE_DIR=\"${autocal_SOURCE_DIR}\"")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(realism PRIVATE -Wall -Wextra -Wpedantic)
endif()

#   gnss_free [--seeds N] [--minutes M] [--threads K] [--quick]
#     GNSS-free calibration on simulated drives: yaw error, flips, time until the turns resolve
#     the 180 deg ambiguity, against the previous fallback and the paper (docs/gnss_free.md).
add_executable(gnss_free gnss_free.cpp)
target_link_libraries(gnss_free PRIVATE autocal::autocal)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(gnss_free PRIVATE -Wall -Wextra -Wpedantic)
endif()

#   convert_memory [--rows N] [--work DIR] [--keep]
#     peak RSS (getrusage of a child per run) and MB/s of `autocal convert`'s streaming path
#     against the in-memory one, on generated SensorLog and Sensor Logger logs of 1x and 10x
#     length (docs/importers.md).
add_executable(convert_memory convert_memory.cpp)
target_link_libraries(convert_memory PRIVATE autocal::autocal)
target_compile_definitions(convert_memory PRIVATE "AUTOCAL_SOURCE_DIR=\"${autocal_SOURCE_DIR}\"")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(convert_memory PRIVATE -Wall -Wextra -Wpedantic)
endif()

#   error_budget [--drives N] [--minutes M] [--device iphone_4s|iphone_4|modern]
#                [--scenario urban|highway] [--seed S] [--threads T]
#     the accurate configuration's yaw error with one simulator effect switched off per row:
#     what limits it early in a drive and at the end (docs/results.md).
find_package(Threads REQUIRED)
add_executable(error_budget error_budget.cpp)
target_link_libraries(error_budget PRIVATE autocal::autocal Threads::Threads)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(error_budget PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()

#   persistence_check [--pairs N] [--minutes M] [--seed S] [--threads T] [--chain K] [--turn D]
#                     [--phone-errors]
#     a saved calibration resumed in the next drive with the same mount: accepted, rejected
#     (with the reason) or pending, and the combined drives' yaw error; with --chain K, chains
#     of K short drives, each resumed from the last (docs/persistence.md).
add_executable(persistence_check persistence_check.cpp)
target_link_libraries(persistence_check PRIVATE autocal::autocal Threads::Threads)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(persistence_check PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()

#   remount_check [--drives N] [--minutes M] [--seed S] [--threads T]
#                 [--false-alarms [--scenario urban|highway] [--device iphone_4s|iphone_4|modern]]
#     remounts mid-drive: detection delay, the calibration carried through the hand (its error
#     against its sigma) and the time until the estimate is converged within 2 deg again, with
#     the carry and from a fresh start; or remounts detected on remount-free drives
#     (docs/results.md).
add_executable(remount_check remount_check.cpp)
target_link_libraries(remount_check PRIVATE autocal::autocal Threads::Threads)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(remount_check PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()

#   throughput [--minutes M] [--repeats R] [--seed S] [--work DIR] [--keep]
#     ns per IMU sample and heap allocations of every shipped configuration (memory flat in
#     trip length), and the trip reader's CSV ingest in MB/s (docs/results.md).
add_executable(throughput throughput.cpp)
target_link_libraries(throughput PRIVATE autocal::autocal)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(throughput PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()

#   compass_baseline [--drives N] [--minutes M] [--seed S] [--threads T] [--wmm FILE]
#     the magnetometer-compass baseline's |yaw error| against the accurate and the paper's
#     configurations on simulated urban drives (iPhone 4S, modern phone, yaw -50..50 deg): the
#     comparison of the paper's Fig. 10 (docs/magnetics.md). Reads tests/data/wmm/WMM2025.COF.
add_executable(compass_baseline compass_baseline.cpp)
target_link_libraries(compass_baseline PRIVATE autocal::autocal Threads::Threads)
target_compile_definitions(compass_baseline PRIVATE "AUTOCAL_SOURCE_DIR=\"${autocal_SOURCE_DIR}\"")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(compass_baseline PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()

#   gyro_tilt [--drives N] [--minutes M] [--seed S]
#     the logged gyro's integral against the true change of the phone's tilt over 1 s and 10 s,
#     per device and condition: whether a gyro could follow the road's grade and bank
#     (docs/results.md, error budget).
add_executable(gyro_tilt gyro_tilt.cpp)
target_link_libraries(gyro_tilt PRIVATE autocal::autocal)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(gyro_tilt PRIVATE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
endif()
