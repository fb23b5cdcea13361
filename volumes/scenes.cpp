#include "volumes/scenes.h"

#include "volumes/patch_files.h"
#include "volumes/points.h"
#include "volumes/slim_file.h"

namespace isopoint {

Scene loadScene(const std::string& input, const LoadOptions& options, double bytesPerPoint) {
  if (isPointInput(input)) {
    PointLoadOptions p;
    p.maxMemory = options.maxMemory;
    p.bytesPerPoint = bytesPerPoint;
    return Scene::points(loadPoints(input, p));
  }
  if (isPatchInput(input)) return Scene::patches(loadPatches(input, options.maxMemory));
  if (isSlimInput(input)) return Scene::slim(loadSlim(input, options.maxMemory));
  return Scene::volume(loadVolume(input, options));
}

}  // namespace isopoint
