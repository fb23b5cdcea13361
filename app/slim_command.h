// `isopoint slim build INPUT... -o model.slim`: a SLIM model (paper 002) fitted once to oriented
// points (point files with normals, synthetic-points: specs, or volumes through their PSS
// samples; several inputs merge) and written as a .slim file (share/slim_format.md).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "app/render_command.h"

namespace isopoint {

struct SlimBuildSettings {
  std::vector<std::string> inputs;
  std::string output;     ///< the .slim file
  std::string registration;  ///< a Stanford .conf: each input moved by its bmesh transform (matched by file name)
  RenderSettings render;  ///< the load, surface and PSS options for volume inputs; render.slim: the fit
};

/// Loads every input, merges their oriented points, fits the model and writes it atomically.
/// Throws UsageError for a bad request (exit 2), VolumeError or std::runtime_error naming the input
/// and the reason (exit 1); nothing is written then.
int runSlimBuild(const SlimBuildSettings& settings, std::ostream& out);

/// `isopoint info model.slim`: what the file holds.
int runSlimInfo(const std::string& path, std::uint64_t maxMemory, std::ostream& out);

}  // namespace isopoint
