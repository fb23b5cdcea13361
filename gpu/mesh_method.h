// The mesh baseline: triangles from OpenVDB's volumeToMesh drawn with a depth test into the shared
// targets (share/shaders/mesh.*).
#pragma once

#include "core/pss.h"
#include "gpu/context.h"
#include "gpu/extraction_method.h"
#include "gpu/program.h"
#include "volumes/mesh.h"

namespace isopoint::gpu {

class MeshMethod final : public ExtractionMethod {
 public:
  /// Uploads the mesh with per-vertex normals taken from the trilinear gradient of `volume`.
  MeshMethod(Context& context, const PssVolume& volume, const TriangleMesh& mesh);
  [[nodiscard]] const char* name() const override { return "mesh"; }
  void extract(const FrameTargets& targets, const Camera& camera, const ProgressFn& progress) override;
  ExtractStats countFragments(const FrameTargets&, const Camera&) override { return {}; }

 private:
  Program program_;
  VertexArray vao_;
  Buffer vertices_, indices_;
  GLsizei indexCount_;
};

}  // namespace isopoint::gpu
