#include "volumes/scenes.h"

namespace isopoint {

Scene loadScene(const std::string& input, const LoadOptions& options, double) {
  return Scene::volume(loadVolume(input, options));
}

}  // namespace isopoint
