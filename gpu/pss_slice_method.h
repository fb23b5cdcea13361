// The main job on the GPU: view-aligned slices through the occupied bricks, front to back with a
// depth test, a PSS projection per fragment (paper 001, section 5.1; share/shaders/pss*.glsl).
#pragma once

#include <memory>
#include <vector>

#include "core/occupancy.h"
#include "core/pss.h"
#include "gpu/context.h"
#include "gpu/extraction_method.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

class PssSliceMethod final : public ExtractionMethod {
 public:
  /// Uploads the volume (the "upload" stage) and builds the program for this surface and method.
  PssSliceMethod(Context& context, const PssVolume& volume, const BrickOccupancy& occupancy, const PssParams& params,
                 TexturePrecision precision);
  [[nodiscard]] const char* name() const override;
  void extract(const FrameTargets& targets, const Camera& camera, const ProgressFn& progress) override;
  ExtractStats countFragments(const FrameTargets& targets, const Camera& camera) override;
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
  VertexArray vao_;
  Buffer vertices_, counters_;
  GLsizei vertexCount_ = 0;
  glm::dmat4 slicesFor_{0.0};  // the view-projection the uploaded slices were cut for
  bool haveSlices_ = false;

  void setStaticUniforms(Program& program) const;
  void setCameraUniforms(Program& program, const Camera& camera) const;
  void uploadSlices(const Camera& camera);
  void bindState(const Program& program) const;
};

}  // namespace isopoint::gpu
