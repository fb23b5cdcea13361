// A speed-versus-error scatter plot drawn by isopoint itself (log-log axes, one marker style and
// colour per series, a legend), written as PNG through OpenImageIO.
#pragma once

#include <string>
#include <vector>

namespace isopoint {

struct PlotPoint {
  double x, y;  ///< positive (log axes)
  int series;
};

struct PlotSpec {
  std::string title, xLabel, yLabel;
  std::vector<std::string> series;  ///< legend names, indexed by PlotPoint::series
  int width = 1000, height = 700;
};

/// Draws the points and writes a PNG atomically; throws std::runtime_error naming the path.
void writeScatterPlot(const std::string& path, const PlotSpec& spec, const std::vector<PlotPoint>& points);

}  // namespace isopoint
