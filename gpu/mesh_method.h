// The mesh baseline: triangles from OpenVDB's volumeToMesh drawn with a depth test into the shared
// targets (share/shaders/mesh.*).
#pragma once

#include "core/pss.h"
#include "gpu/scene_method.h"
#include "gpu/program.h"
#include "core/triangle_mesh.h"

namespace isopoint::gpu {

class MeshMethod final : public SceneMethod {
 public:
  /// Uploads the mesh with per-vertex normals taken from the trilinear gradient of `volume`.
  MeshMethod(const PssVolume& volume, const TriangleMesh& mesh);
  /// Uploads the mesh with the given per-vertex normals (one per position).
  MeshMethod(const TriangleMesh& mesh, const std::vector<glm::vec3>& normals, const char* name = "mesh");
  [[nodiscard]] const char* name() const override { return name_; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;

 private:
  Program program_;
  VertexArray vao_;
  Buffer vertices_, indices_;
  GLsizei indexCount_;
  const char* name_ = "mesh";
  void upload(const TriangleMesh& mesh, const std::vector<glm::vec3>& normals);
};

}  // namespace isopoint::gpu
