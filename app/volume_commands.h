// `isopoint info` and `isopoint convert`: looking into a volume, and handing it to other tools.
#pragma once

#include <ostream>
#include <string>

#include "volumes/load.h"
#include "volumes/writers.h"

namespace isopoint {

struct InfoSettings {
  std::string input;
  LoadOptions load;
};

struct ConvertSettings {
  std::string input, output;
  LoadOptions load;
  WriteOptions write;
};

/// Prints the header, then reads the samples (cropped and downsampled as asked, within the
/// memory budget) for the value range and a text histogram, and the memory a default render
/// needs. Returns the exit code; throws VolumeError for unreadable input.
int runInfo(const InfoSettings& settings, std::ostream& out);

/// Reads the input (cropped and downsampled as asked) and writes it by the output's extension;
/// refuses to write onto the input. Throws with the file and the reason.
int runConvert(const ConvertSettings& settings, std::ostream& out);

/// The histogram `info` prints: `bins` rows of counts with bars on a log scale.
[[nodiscard]] std::string textHistogram(const Grid& grid, int bins, int width);

}  // namespace isopoint
