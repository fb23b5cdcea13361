#include "gpu/mesh_method.h"

#include <stdexcept>

namespace isopoint::gpu {

namespace {

// Per-vertex normals from the trilinear gradient of the volume at each vertex.
std::vector<glm::vec3> gradientNormals(const PssVolume& volume, const TriangleMesh& mesh) {
  const Grid& g = volume.grid;
  std::vector<glm::vec3> normals;
  normals.reserve(mesh.positions.size());
  for (const glm::vec3& p : mesh.positions) {
    glm::dvec3 idx = g.toIndex(glm::dvec3(p));
    glm::dvec3 n;
    for (int a = 0; a < 3; ++a)
      n[a] = trilinearAt(g.dims, idx, [&](int i, int j, int k) { return double(volume.gradient.at(g, i, j, k)[a]); });
    normals.emplace_back(n);
  }
  return normals;
}

}  // namespace

MeshMethod::MeshMethod(const PssVolume& volume, const TriangleMesh& mesh) : MeshMethod(mesh, gradientNormals(volume, mesh)) {}

MeshMethod::MeshMethod(const TriangleMesh& mesh, const std::vector<glm::vec3>& normals, const char* name)
    : program_({{GL_VERTEX_SHADER, {"camera.glsl", "mesh.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "mesh.frag"}}}, {}, {}),
      vao_(VertexArray::create()),
      vertices_(Buffer::create()),
      indices_(Buffer::create()),
      indexCount_(GLsizei(mesh.triangles.size() * 3)),
      name_(name) {
  upload(mesh, normals);
}

void MeshMethod::upload(const TriangleMesh& mesh, const std::vector<glm::vec3>& normals) {
  if (normals.size() != mesh.positions.size()) throw std::invalid_argument("a mesh needs one normal per vertex");
  std::vector<glm::vec3> interleaved;
  interleaved.reserve(mesh.positions.size() * 2);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    interleaved.push_back(mesh.positions[i]);
    interleaved.push_back(normals[i]);
  }
  glNamedBufferData(vertices_.id(), GLsizeiptr(interleaved.size() * sizeof(glm::vec3)), interleaved.data(), GL_STATIC_DRAW);
  glNamedBufferData(indices_.id(), GLsizeiptr(mesh.triangles.size() * sizeof(glm::uvec3)), mesh.triangles.data(), GL_STATIC_DRAW);
  glVertexArrayVertexBuffer(vao_.id(), 0, vertices_.id(), 0, 2 * sizeof(glm::vec3));
  glVertexArrayElementBuffer(vao_.id(), indices_.id());
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(vao_.id(), a);
    glVertexArrayAttribFormat(vao_.id(), a, 3, GL_FLOAT, GL_FALSE, a * sizeof(glm::vec3));
    glVertexArrayAttribBinding(vao_.id(), a, 0);
  }
  checkGlError("mesh upload");
}

void MeshMethod::draw(const FrameTargets&) {
  program_.validate();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawElements(GL_TRIANGLES, indexCount_, GL_UNSIGNED_INT, nullptr);
  checkGlError("mesh draw");
}

}  // namespace isopoint::gpu
