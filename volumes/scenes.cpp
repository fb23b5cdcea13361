#include "volumes/scenes.h"

#include "volumes/points.h"

namespace isopoint {

Scene loadScene(const std::string& input, const LoadOptions& options, double bytesPerPoint) {
  if (isPointInput(input)) {
    PointLoadOptions p;
    p.maxMemory = options.maxMemory;
    p.bytesPerPoint = bytesPerPoint;
    return Scene::points(loadPoints(input, p));
  }
  return Scene::volume(loadVolume(input, options));
}

}  // namespace isopoint
