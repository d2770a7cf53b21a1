#pragma once
/// @file
/// The paper's analytic Figs. 2-4: Sine-Gordon kink-antikink, KdV soliton-antisoliton and the
/// kink-soliton product over (t, x), as CSV grids and PNG surfaces.

#include <filesystem>

#include "model/torque_drive.h"

namespace kneecosim {

/// Writes kink.csv, soliton.csv, kink_soliton.csv into `folder` and plots them. Returns false if
/// the plots failed (the CSVs are kept).
bool WriteAnalyticFigures(const model::TorqueDriveParams& drive,
                          const std::filesystem::path& folder, double t_end_s, double x_max,
                          int grid_points);

}  // namespace kneecosim
