#include "dds/shm_cleanup.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace kneecosim {

namespace fs = std::filesystem;

namespace {

/// A file changed this recently may be between its creation and its lock or mapping.
constexpr std::chrono::seconds kMinimumAge{1};

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// Old enough and ours: another user's processes may be invisible in /proc (and /dev/shm's
/// sticky bit would refuse the removal anyway).
bool OldEnough(const fs::path& file) {
  struct stat status {};
  if (stat(file.c_str(), &status) != 0 || status.st_uid != geteuid()) return false;
  const auto newest = std::max(status.st_mtim.tv_sec, status.st_ctim.tv_sec);
  return std::chrono::seconds(time(nullptr) - newest) >= kMinimumAge;
}

/// `fastrtps_` + 16 hex digits + `_el`: a participant segment's lock file.
bool IsSegmentLock(const std::string& name) {
  if (!StartsWith(name, "fastrtps_") || !EndsWith(name, "_el")) return false;
  const std::string id = name.substr(9, name.size() - 9 - 3);
  if (id.size() != 16) return false;
  return id.find_first_not_of("0123456789abcdef") == std::string::npos;
}

/// Every file of `folder` that some live process of ours maps (/proc/<pid>/maps).
std::set<std::string> MappedFiles(const fs::path& folder) {
  std::set<std::string> mapped;
  std::error_code error;
  const std::string prefix = folder.string() + "/";
  for (const auto& entry : fs::directory_iterator("/proc", error)) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps(entry.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto at = line.find(prefix);
      if (at == std::string::npos) continue;
      std::string file = line.substr(at + prefix.size());
      if (EndsWith(file, " (deleted)")) file.resize(file.size() - 10);
      mapped.insert(file);
    }
  }
  return mapped;
}

}  // namespace

SharedMemoryCleanup CleanStaleSharedMemory(const fs::path& folder) {
  SharedMemoryCleanup removed;
  std::error_code error;
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    names.push_back(entry.path().filename().string());
  }
  if (error) return removed;

  // Segments: the owner holds an exclusive flock on the _el file for the segment's lifetime
  // (as `fastdds shm clean` tests). Remove both files while holding the lock ourselves.
  for (const std::string& name : names) {
    if (!IsSegmentLock(name)) continue;
    const fs::path lock_file = folder / name;
    const fs::path segment = folder / name.substr(0, name.size() - 3);
    if (!OldEnough(lock_file)) continue;
    const int fd = open(lock_file.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      fs::remove(segment, error);
      if (fs::remove(lock_file, error)) ++removed.segments;
    }
    close(fd);
  }

  // Data-sharing segments: no lock file; stale once no process maps them (the writer and its
  // readers map them while they live).
  std::vector<std::string> datasharing;
  for (const std::string& name : names) {
    if (StartsWith(name, "fast_datasharing_") && OldEnough(folder / name)) {
      datasharing.push_back(name);
    }
  }
  if (!datasharing.empty()) {
    const std::set<std::string> mapped = MappedFiles(folder);
    for (const std::string& name : datasharing) {
      if (mapped.contains(name)) continue;
      // The writer may have created the file and not mapped it yet: OldEnough covers that.
      if (fs::remove(folder / name, error)) ++removed.datasharing;
    }
  }
  return removed;
}

}  // namespace kneecosim
