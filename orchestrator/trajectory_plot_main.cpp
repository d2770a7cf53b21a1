// kneecosim-plot: draws a run's trajectory.png (the paper's Fig. 6 layout: q and q' of both knees,
// plus the crank with --crank) with PLplot's pngcairo driver, in a tenth of the CPU time that
// starting Python and matplotlib takes. A process of its own because PLplot ends the process on
// any error of its own (plexit): a failed plot must never cost the run that asked for it.
//
// Usage: kneecosim-plot --csv trajectory.csv --out trajectory.png [--title TEXT] [--crank]
// Writes OUT.partial and renames it once complete. Exit status 0 done, 2 bad input.

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "orchestrator/output.h"
#include "runtime/trajectory.h"

namespace {

struct Panel {
  double kneecosim::TrajectoryRow::*column;
  const char* title;
  const char* y_label;
  int colour;  ///< PLplot colour map 0 index, set in main
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "kneecosim-plot: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using kneecosim::TrajectoryRow;
  std::string csv, out, title = "Knee extension-flexion cycle";
  bool crank = false;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--crank") {
      crank = true;
    } else if (i + 1 < argc && argument == "--csv") {
      csv = argv[++i];
    } else if (i + 1 < argc && argument == "--out") {
      out = argv[++i];
    } else if (i + 1 < argc && argument == "--title") {
      title = argv[++i];
    } else {
      return Fail("unknown argument '" + argument +
                  "'; usage: kneecosim-plot --csv CSV --out PNG [--title TEXT] [--crank]");
    }
  }
  if (csv.empty() || out.empty()) return Fail("--csv and --out are required");
  std::vector<TrajectoryRow> rows;
  try {
    rows = kneecosim::ReadTrajectory(csv);
  } catch (const std::exception& error) {
    return Fail(error.what());
  }
  if (rows.size() < 2) return Fail(csv + ": fewer than 2 rows");
  for (const TrajectoryRow& row : rows) {
    for (const double value : {row.t_s, row.left_q, row.left_qdot, row.right_q, row.right_qdot,
                               row.crank_theta, row.crank_omega}) {
      if (!std::isfinite(value)) return Fail(csv + ": a value is not finite");
    }
  }
  std::vector<Panel> panels = {
      {&TrajectoryRow::left_q, "Left knee (quadriceps extension)", "angle q (rad)", 2},
      {&TrajectoryRow::left_qdot, "Left knee (quadriceps extension)", "angular velocity q' (rad/s)",
       2},
      {&TrajectoryRow::right_q, "Right knee (hamstrings flexion)", "angle q (rad)", 3},
      {&TrajectoryRow::right_qdot, "Right knee (hamstrings flexion)", "angular velocity q' (rad/s)",
       3}};
  if (crank) {
    panels.push_back({&TrajectoryRow::crank_theta, "Crank angle #gh(t)", "#gh (rad)", 4});
    panels.push_back({&TrajectoryRow::crank_omega, "Crank speed #gw(t)", "#gw (rad/s)", 4});
  }
  const int panel_rows = static_cast<int>(panels.size()) / 2;
  std::vector<double> t(rows.size()), y(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) t[i] = rows[i].t_s;

  const std::string partial = out + ".partial";
  plsdev("pngcairo");
  plsfnam(partial.c_str());
  plspage(150, 150, 1800, 540 * panel_rows + 60, 0, 0);  // 150 dpi, 12 in wide, 3.6 in per row
  plscolbg(255, 255, 255);
  plscol0(1, 0, 0, 0);        // axes and text
  plscol0(2, 31, 119, 180);   // left: matplotlib's tab:blue
  plscol0(3, 214, 39, 40);    // right: tab:red
  plscol0(4, 44, 160, 44);    // crank: tab:green
  plscol0(5, 222, 222, 222);  // grid
  plssub(2, panel_rows);
  plinit();
  plcol0(1);
  bool first = true;
  for (const Panel& panel : panels) {
    for (std::size_t i = 0; i < rows.size(); ++i) y[i] = rows[i].*panel.column;
    const auto [low, high] = std::minmax_element(y.begin(), y.end());
    const double margin = std::max((*high - *low) * 0.05, 1e-9);
    pladv(0);
    // The first row leaves room above its panel titles for the figure's title.
    plvpor(0.15, 0.95, 0.17, first || &panel == &panels[1] ? 0.70 : 0.80);
    plwind(t.front(), t.back(), *low - margin, *high + margin);
    plcol0(5);
    plbox("g", 0, 0, "g", 0, 0);
    plcol0(1);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    pllab("t (s)", panel.y_label, panel.title);
    if (first)
      plmtex("t", 5.2, 0.0, 0.0, title.c_str());  // above the first panel (a subpage clips)
    first = false;
    plcol0(panel.colour);
    plwidth(1.2);
    plline(static_cast<PLINT>(t.size()), t.data(), y.data());
    plwidth(1.0);
    plcol0(1);
  }
  plend();
  std::error_code error;
  fs::rename(partial, out, error);
  if (error) return Fail(out + ": " + error.message());
  return 0;
}
