#pragma once
/// @file
/// Fast DDS 2.9 leaves its shared-memory files in /dev/shm behind when a process is killed:
/// `fastrtps_<id>` segments (with an `_el` lock file) and `fast_datasharing_<writer guid>`
/// segments. Every kneecosim process removes the stale ones at start-up and at shutdown, so a
/// series of crashed runs does not fill /dev/shm. A file is stale only when no live process can
/// be using it: a segment whose `_el` lock file nobody holds (the test `fastdds shm clean` uses),
/// a data-sharing file that no live process maps (/proc/<pid>/maps). Files younger than one
/// second are left alone (a process may be between creating and locking or mapping them). Port
/// files (`fastrtps_port<N>`) are left to Fast DDS, which resets a zombie port when it reopens
/// it; their number is bounded by the ports in use, not by the number of runs.

#include <filesystem>

namespace kneecosim {

/// What one cleanup removed (files).
struct SharedMemoryCleanup {
  int segments = 0;     ///< fastrtps_<id> segments (each with its _el lock file)
  int datasharing = 0;  ///< fast_datasharing_* files
};

/// Removes the stale Fast DDS files in `folder` (default /dev/shm). Never throws; never removes
/// a file a live process holds locked or mapped.
SharedMemoryCleanup CleanStaleSharedMemory(const std::filesystem::path& folder = "/dev/shm");

}  // namespace kneecosim
