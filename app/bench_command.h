// `isopoint bench`: a matrix of inputs x methods x parameters, each run through the render
// pipeline on one shared GL context, written as bench.json, bench.csv, bench.md and bench.png.
#pragma once

#include <string>

namespace isopoint {

struct BenchSettings {
  std::string suite = "quick";  ///< quick | full
  int width = 0, height = 0;    ///< 0: the suite's default (quick 128^2, full 256^2)
  std::string outDir = "out/bench";
  int frames = 0;               ///< 0: the suite's default (quick 3, full 5): 1 warm-up + medians
  std::string dataDir;          ///< ../shared/data for the real CT inputs of the full suite (time only)
};

/// Runs the suite and writes the four files; returns the number of records. Throws on errors.
int runBench(const BenchSettings& settings);

}  // namespace isopoint
