#include "app/analytic_figures.h"

#include <fmt/format.h>

#include <fstream>
#include <functional>

#include "orchestrator/output.h"

namespace kneecosim {

bool WriteAnalyticFigures(const model::TorqueDriveParams& drive,
                          const std::filesystem::path& folder, double t_end_s, double x_max,
                          int grid_points) {
  const auto write = [&](const char* name, const std::function<double(double, double)>& field) {
    std::ofstream out(folder / name);
    out << "t,x,value\n";
    for (int i = 0; i < grid_points; ++i) {
      const double t = t_end_s * i / (grid_points - 1);
      for (int j = 0; j < grid_points; ++j) {
        const double x = x_max * j / (grid_points - 1);
        out << fmt::format("{:.17g},{:.17g},{:.17g}\n", t, x, field(t, x));
      }
    }
  };
  write("kink.csv", [&](double t, double x) { return model::SineGordonKink(drive, x, t); });
  write("soliton.csv", [&](double t, double x) { return model::KdvSoliton(drive, x, t); });
  write("kink_soliton.csv", [&](double t, double x) {
    model::TorqueDriveParams at_x = drive;
    at_x.muscle_length_change_cm = x;
    return model::EvaluateTorqueDrive(at_x, t).torque;
  });
  return RunPlotScript({{"analytic", "--dir", folder.string()}});
}

}  // namespace kneecosim
