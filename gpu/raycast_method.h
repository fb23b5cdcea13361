// The ray-cast baseline in the same GL backend as the PSS (share/shaders/raycast.frag; CPU twin
// core/raycast.cpp): one full-screen pass, first hit per pixel.
#pragma once

#include "core/occupancy.h"
#include "core/pss.h"
#include "core/raycast.h"
#include "gpu/scene_method.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

class RaycastMethod final : public SceneMethod {
 public:
  /// Uploads the volume and the brick flags; `volume.surface` must be an iso-surface.
  RaycastMethod(const PssVolume& volume, const BrickOccupancy& occupancy, const RaycastParams& params,
                TexturePrecision precision);
  [[nodiscard]] const char* name() const override { return "raycast"; }
  void prepareFrame(const Camera&) override {}
  /// One full-screen pass; the hit's depth is written.
  void draw(const FrameTargets& targets) override;

 private:
  VolumeTexture volume_;
  Texture bricks_;
  Program program_;
  VertexArray vao_;
};

}  // namespace isopoint::gpu
