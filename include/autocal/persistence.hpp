/// \file persistence.hpp
/// Persistence: save a calibration and resume from it in the next drive, with checks that the
/// phone has not moved (docs/persistence.md).
///
/// ```cpp
/// autocal::calibrator<autocal::configs::accurate> cal;
/// cal.resume(autocal::persistence::read_saved_calibration("mount.json"));  // the last drive's
/// // ... push the drive's samples ...
/// if (const std::optional<autocal::saved_calibration> s = cal.save("accurate"))
///   autocal::persistence::write_saved_calibration("mount.json", *s);
/// ```
/// - persistence/saved_calibration.hpp: the record (`saved_calibration`) and the resume checks'
///   parameters (`resume_parameters`); the verdict is `mount_estimate::resume` (estimate.hpp).
/// - persistence/state_file.hpp: the record as a JSON file, read and written exactly.
#pragma once

#include "autocal/persistence/saved_calibration.hpp"
#include "autocal/persistence/state_file.hpp"
