// The main job on the GPU: view-aligned slices through the occupied bricks, front to back with a
// depth test, a PSS projection per fragment (paper 001, section 5.1; share/shaders/pss*.glsl).
#pragma once

#include <memory>
#include <vector>

#include "core/occupancy.h"
#include "core/pss.h"
#include "gpu/scene_method.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

class PssSliceMethod final : public SceneMethod {
 public:
  /// Uploads the volume (the "upload" stage) and builds the program for this surface and method.
  PssSliceMethod(const PssVolume& volume, const BrickOccupancy& occupancy, const PssParams& params,
                 TexturePrecision precision);
  [[nodiscard]] const char* name() const override;
  /// Cuts the slices for the view (tiles and the counting pass of one frame reuse them).
  void prepareFrame(const Camera& camera) override;
  void draw(const FrameTargets& targets) override;
  /// The fragments carry their slice's depth, within b of the hit.
  [[nodiscard]] bool exactDepth() const override { return false; }
  /// With the fallback, its hits go through the accumulation targets (fallback.frag).
  [[nodiscard]] bool blends() const override { return bool(fallback_); }
  [[nodiscard]] Counters countFragments(const FrameTargets& targets) override;
  /// The counts of the last countFragments(), by field.
  [[nodiscard]] const ExtractStats& stats() const { return stats_; }
  [[nodiscard]] std::size_t textureBytes() const { return volume_.bytes(); }

 private:
  const Grid& grid_;
  const BrickOccupancy& occupancy_;
  PssParams params_;
  PssConstants constants_;
  SurfaceSpec surface_;
  VolumeTexture volume_;
  Program program_;
  std::unique_ptr<Program> countingProgram_;  // built on first use
  Texture bricks_;                            // for the fallback's march
  std::unique_ptr<Program> fallback_;         // iso-surfaces with params.fallback
  VertexArray vao_;
  Buffer vertices_, counters_;
  GLsizei vertexCount_ = 0;
  glm::dmat4 slicesFor_{0.0};  // the view-projection the uploaded slices were cut for
  bool haveSlices_ = false;
  ExtractStats stats_;

  void setStaticUniforms(Program& program) const;
  void bindState(const Program& program) const;
  void drawFallback(const FrameTargets& targets);
};

}  // namespace isopoint::gpu
