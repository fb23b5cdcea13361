// The ray-cast baseline in the same GL backend as the PSS (share/shaders/raycast.frag; CPU twin
// core/raycast.cpp): one full-screen pass, first hit per pixel.
#pragma once

#include "core/occupancy.h"
#include "core/pss.h"
#include "core/raycast.h"
#include "gpu/context.h"
#include "gpu/extraction_method.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

class RaycastMethod final : public ExtractionMethod {
 public:
  /// Uploads the volume and the brick flags; `volume.surface` must be an iso-surface.
  RaycastMethod(Context& context, const PssVolume& volume, const BrickOccupancy& occupancy, const RaycastParams& params,
                TexturePrecision precision);
  [[nodiscard]] const char* name() const override { return "raycast"; }
  void extract(const FrameTargets& targets, const Camera& camera, const ProgressFn& progress) override;
  /// The ray caster keeps no fragment counts.
  ExtractStats countFragments(const FrameTargets& targets, const Camera& camera) override { return {}; }

 private:
  VolumeTexture volume_;
  Texture bricks_;
  Program program_;
  VertexArray vao_;
};

}  // namespace isopoint::gpu
