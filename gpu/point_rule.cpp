#include "gpu/point_rule.h"

#include "gpu/gl.h"

namespace isopoint::gpu {

namespace {
constexpr GLenum kPointSprite = 0x8861;  // GL_POINT_SPRITE: compatibility profiles only
}  // namespace

bool legacyPointsAvailable() {
  GLint mask = 0;
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
  return (mask & GL_CONTEXT_COMPATIBILITY_PROFILE_BIT) != 0;
}

void usePointRule(PointRule rule) {
  if (!legacyPointsAvailable()) return;  // a core context: sprites, the only rule it has
  if (rule == PointRule::Sprite) glEnable(kPointSprite);
  else glDisable(kPointSprite);
}

}  // namespace isopoint::gpu
