// kneecosim-plot: draws a run's trajectory.png (the paper's Fig. 6 layout: q and q' of both knees,
// plus the crank with --crank) with PLplot's pngcairo driver, in a tenth of the CPU time that
// starting Python and matplotlib takes. A process of its own because PLplot ends the process on
// any error of its own (plexit): a failed plot must never cost the run that asked for it.
//
// A run of any length is read a row at a time and drawn as its envelope at the picture's width
// (Envelope below): the memory does not grow with the run.
//
// Usage: kneecosim-plot --csv trajectory.csv --out trajectory.png [--title TEXT] [--crank]
// Writes OUT.partial and renames it once complete. Exit status 0 done, 2 bad input.

#include <plplot.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "orchestrator/output.h"
#include "runtime/trajectory.h"

namespace {

struct Panel {
  std::size_t column;  ///< in Envelope::Columns
  const char* title;
  const char* y_label;
  int colour;  ///< PLplot colour map 0 index, set in main
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "kneecosim-plot: %s\n", message.c_str());
  return 2;
}

/// The rows of a trajectory of any length as at most 2 x kBuckets buckets of consecutive rows,
/// each keeping the lowest and the highest value of every column with their times: drawn in time
/// order they give the curve's envelope at the width of the picture (1800 pixels), and the
/// memory does not grow with the run (an hour is 3.6 million rows). Buckets are merged in pairs
/// whenever there are 2 x kBuckets of them.
class Envelope {
 public:
  static constexpr std::size_t kBuckets = 4096;
  static constexpr std::size_t kColumns = 6;
  /// The plotted columns of a row: left q, q', right q, q', crank theta, theta'.
  static std::array<double, kColumns> Columns(const kneecosim::TrajectoryRow& row) {
    return {row.left_q,     row.left_qdot,   row.right_q,
            row.right_qdot, row.crank_theta, row.crank_omega};
  }

  void Add(const kneecosim::TrajectoryRow& row) {
    const auto values = Columns(row);
    if (rows_in_last_ == 0) {
      Bucket bucket;
      for (std::size_t c = 0; c < kColumns; ++c)
        bucket[c] = {row.t_s, values[c], row.t_s, values[c]};
      buckets_.push_back(bucket);
    } else {
      for (std::size_t c = 0; c < kColumns; ++c)
        Widen(buckets_.back()[c], {row.t_s, values[c], row.t_s, values[c]});
    }
    first_t_ = std::min(first_t_, row.t_s);
    last_t_ = std::max(last_t_, row.t_s);
    ++rows_;
    if (++rows_in_last_ < rows_per_bucket_) return;
    rows_in_last_ = 0;
    if (buckets_.size() < 2 * kBuckets) return;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      buckets_[i] = buckets_[2 * i];
      for (std::size_t c = 0; c < kColumns; ++c) Widen(buckets_[i][c], buckets_[2 * i + 1][c]);
    }
    buckets_.resize(kBuckets);
    rows_per_bucket_ *= 2;
  }

  std::size_t rows() const { return rows_; }
  double first_t() const { return first_t_; }
  double last_t() const { return last_t_; }

  /// Column c's points in time order: each bucket's low and high, the earlier first.
  void Points(std::size_t c, std::vector<double>& t, std::vector<double>& y) const {
    t.clear();
    y.clear();
    for (const Bucket& bucket : buckets_) {
      const Extremes& e = bucket[c];
      const bool low_first = e.t_low <= e.t_high;
      t.push_back(low_first ? e.t_low : e.t_high);
      y.push_back(low_first ? e.low : e.high);
      if (e.t_low != e.t_high) {
        t.push_back(low_first ? e.t_high : e.t_low);
        y.push_back(low_first ? e.high : e.low);
      }
    }
  }

 private:
  struct Extremes {
    double t_low, low, t_high, high;
  };
  using Bucket = std::array<Extremes, kColumns>;
  static void Widen(Extremes& into, const Extremes& other) {
    if (other.low < into.low) into.t_low = other.t_low, into.low = other.low;
    if (other.high > into.high) into.t_high = other.t_high, into.high = other.high;
  }

  std::vector<Bucket> buckets_;
  std::size_t rows_per_bucket_ = 1;
  std::size_t rows_in_last_ = 0;
  std::size_t rows_ = 0;
  double first_t_ = INFINITY, last_t_ = -INFINITY;
};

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
  Envelope envelope;
  bool finite = true;
  try {
    kneecosim::ForEachTrajectoryRow(csv, [&](std::size_t, const TrajectoryRow& row) {
      for (const double value : {row.t_s, row.left_q, row.left_qdot, row.right_q, row.right_qdot,
                                 row.crank_theta, row.crank_omega}) {
        finite = finite && std::isfinite(value);
      }
      if (finite) envelope.Add(row);
    });
  } catch (const std::exception& error) {
    return Fail(error.what());
  }
  if (!finite) return Fail(csv + ": a value is not finite");
  if (envelope.rows() < 2) return Fail(csv + ": fewer than 2 rows");
  std::vector<Panel> panels = {
      {0, "Left knee (quadriceps extension)", "angle q (rad)", 2},
      {1, "Left knee (quadriceps extension)", "angular velocity q' (rad/s)", 2},
      {2, "Right knee (hamstrings flexion)", "angle q (rad)", 3},
      {3, "Right knee (hamstrings flexion)", "angular velocity q' (rad/s)", 3}};
  if (crank) {
    panels.push_back({4, "Crank angle #gh(t)", "#gh (rad)", 4});
    panels.push_back({5, "Crank speed #gw(t)", "#gw (rad/s)", 4});
  }
  const int panel_rows = static_cast<int>(panels.size()) / 2;
  std::vector<double> t, y;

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
    envelope.Points(panel.column, t, y);
    const auto [low, high] = std::minmax_element(y.begin(), y.end());
    const double margin = std::max((*high - *low) * 0.05, 1e-9);
    pladv(0);
    // The first row leaves room above its panel titles for the figure's title.
    plvpor(0.15, 0.95, 0.17, first || &panel == &panels[1] ? 0.70 : 0.80);
    plwind(envelope.first_t(), envelope.last_t(), *low - margin, *high + margin);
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
