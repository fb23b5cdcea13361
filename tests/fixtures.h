// Test fixtures for the formats isopoint reads but does not write: MetaImage and DICOM series
// (written here with GDCM), and VDB grids of other value types; plus a temporary folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/grid.h"

namespace isopoint::test {

/// A fresh folder under the system temp dir, removed with its contents at scope exit.
class TempFolder {
 public:
  explicit TempFolder(const std::string& tag);
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  [[nodiscard]] std::string path(const std::string& name) const { return (path_ / name).string(); }
  /// Writes bytes to `name` and returns its path.
  std::string file(const std::string& name, const std::string& bytes) const;
  [[nodiscard]] std::size_t entries() const;

 private:
  std::filesystem::path path_;
};

/// `.mha` (LOCAL data) of a RAS grid, in ITK's LPS convention, big-endian float samples.
void writeMetaImageFixture(const Grid& grid, const std::string& path);
/// One CT image per slice in `folder`, LPS positions, u16 pixels with RescaleIntercept `intercept`
/// (the grid's values must be whole numbers in [intercept, intercept + 65535]). File names run
/// against the slice order so a reader that sorts by name gets it wrong.
void writeDicomSeriesFixture(const Grid& grid, const std::string& folder, double intercept);
/// A .vdb with one grid of `type`: "double", "int32", "half", "vec3s", "levelset", "fog", "empty".
void writeVdbFixture(const std::string& path, const std::string& type);

/// Runs the isopoint executable with `args`; stdout and stderr together.
struct CliResult {
  int code;
  std::string output;
};
[[nodiscard]] CliResult runIsopoint(const std::string& args);

/// How a run under a deadline ended.
struct TimedRun {
  int code = -1;          ///< exit status, -1 when a signal or the deadline ended it
  int signal = 0;         ///< the signal that ended it, or 0
  bool timedOut = false;  ///< killed at the deadline
  std::string output;     ///< stdout and stderr together
  double seconds = 0;
  /// wait4's ru_maxrss: the peak RSS of the largest of isopoint and the workers it reaped (the
  /// kernel keeps the maximum, not the sum, so twice it bounds isopoint plus one worker).
  long peakKiB = 0;
};
/// Runs the isopoint executable with `args` (no shell), killed with SIGKILL past `deadline` seconds.
[[nodiscard]] TimedRun runIsopointTimed(const std::vector<std::string>& args, double deadline);

}  // namespace isopoint::test
