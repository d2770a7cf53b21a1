#pragma once
/// @file
/// `kneecosim scenarios` and `kneecosim compare`: the parts without the command-line parser
/// (app/main.cpp binds their options).

#include <filesystem>
#include <string>

namespace kneecosim {

/// `kneecosim scenarios [DIR]`: every scenario file of `dir` (default: the shipped scenarios/)
/// with its name, description and main keys. Throws ConfigError for a folder with none.
int RunScenariosCommand(const std::filesystem::path& dir);

/// The shipped scenarios/ folder (the source tree's, compiled in).
std::filesystem::path ShippedScenariosFolder();

/// What `kneecosim compare` is told.
struct CompareOptions {
  std::filesystem::path a, b;  ///< run folders (their trajectory.csv) or trajectory CSV files
  std::filesystem::path plot;  ///< "": no plot
};

/// `kneecosim compare RUN_A RUN_B [--plot FILE]`: the largest |A - B| of every column, where it
/// happens and the values there; exit 0 (ConfigError, exit 2, for runs on different time grids,
/// a missing or unreadable trajectory, a --plot file that exists).
int RunCompareCommand(const CompareOptions& options);

}  // namespace kneecosim
