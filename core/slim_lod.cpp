#include "core/slim_lod.h"

namespace isopoint {

bool slimCoverStands(const Camera& camera, const glm::dvec3& centre, double radius, double pixels) {
  return pixels > 0.0 && radius <= pixels * pixelScale(camera, centre);
}

std::vector<int> slimLodCut(const SlimModel& model, const Camera& camera, double pixels) {
  std::vector<int> cut;
  if (model.root < 0) {
    for (std::size_t i = 0; i < model.surfels.size(); ++i)
      if (model.surfels[i].leaf) cut.push_back(int(i));
    return cut;
  }
  std::vector<int> stack = {model.root};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const Surfel& s = model.surfels[std::size_t(i)];
    if (s.leaf || (s.cover && slimCoverStands(camera, s.centre, s.radius, pixels))) {
      cut.push_back(i);
      continue;
    }
    for (int c = s.firstChild + s.childCount; c-- > s.firstChild;) stack.push_back(c);
  }
  return cut;
}

}  // namespace isopoint
