#include "gpu/point_pss_passes.h"

#include <array>
#include <stdexcept>
#include <string>

#include "gpu/frame_targets.h"

namespace isopoint::gpu {

namespace {

const std::vector<std::string> kFragmentFiles = {"camera.glsl",  "kernel/dialect.glsl",   "kernel/constants.glsl",
                                                 "kernel/solvers.glsl", "kernel/fits.glsl", "point_grid.glsl",
                                                 "kernel/point_pss.glsl", "point_passes.frag"};
const std::vector<std::string> kUniforms = {"uPgOrigin", "uPgCell",        "uPgDims",        "uPointH",
                                            "uPointBall", "uPointIterations", "uPointTolerance", "uDiscRadius"};

Program passProgram(int pass, bool discs) {
  return Program({{GL_VERTEX_SHADER, discs ? std::vector<std::string>{"camera.glsl", "point_disc.vert"}
                                           : std::vector<std::string>{"fullscreen.vert"}},
                  {GL_FRAGMENT_SHADER, kFragmentFiles}},
                 {{"PASS", std::to_string(pass)}}, kUniforms);
}

Framebuffer framebuffer(const std::vector<const Texture*>& colours, const Texture* depth) {
  Framebuffer f = Framebuffer::create();
  std::vector<GLenum> bufs;
  for (std::size_t i = 0; i < colours.size(); ++i) {
    glNamedFramebufferTexture(f.id(), GLenum(GL_COLOR_ATTACHMENT0 + i), colours[i]->id(), 0);
    bufs.push_back(GLenum(GL_COLOR_ATTACHMENT0 + i));
  }
  if (depth) glNamedFramebufferTexture(f.id(), GL_DEPTH_ATTACHMENT, depth->id(), 0);
  glNamedFramebufferDrawBuffers(f.id(), GLsizei(bufs.size()), bufs.data());
  if (glCheckNamedFramebufferStatus(f.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("point PSS pass targets are incomplete");
  return f;
}

void clearColours(const Framebuffer& f, int count) {
  const float zero[4] = {0, 0, 0, 0};
  for (int i = 0; i < count; ++i) glClearNamedFramebufferfv(f.id(), GL_COLOR, i, zero);
}

void bindTextures(const std::vector<const Texture*>& textures) {
  for (std::size_t i = 0; i < textures.size(); ++i) glBindTextureUnit(GLuint(i), textures[i]->id());
}

}  // namespace

struct PointPssPassesMethod::Passes {
  Program intersect = passProgram(1, true), covariance = passProgram(2, true), normals = passProgram(3, false),
          system = passProgram(4, true), solve = passProgram(5, false), resolve = passProgram(6, false);
  VertexArray vao = VertexArray::create();
  Buffer points = Buffer::create(), fits = Buffer::create(), dummy = Buffer::create();
  int width = 0, height = 0;
  // Per size: the rays' state (ping-pong R, G, F), the first intersection, the sums.
  std::vector<Texture> tex;
  std::vector<Framebuffer> fb;

  enum { R0, N0, RA, GA, FA, RB, GB, FB, C0, C1, C2, NRM, M0, M1, M2, M3, DEPTH, COUNT };
  enum { F_INTERSECT, F_COVARIANCE, F_NORMAL, F_SYSTEM, F_SOLVE_AB, F_SOLVE_BA };

  void resize(int w, int h) {
    if (w == width && h == height) return;
    tex.clear();
    fb.clear();
    for (int i = 0; i < COUNT; ++i) tex.push_back(renderTarget2D(i == DEPTH ? GL_DEPTH_COMPONENT32F : GL_RGBA32F, w, h));
    fb.push_back(framebuffer({&tex[R0], &tex[N0], &tex[RA], &tex[GA]}, &tex[DEPTH]));
    fb.push_back(framebuffer({&tex[C0], &tex[C1], &tex[C2]}, nullptr));
    fb.push_back(framebuffer({&tex[NRM]}, nullptr));
    fb.push_back(framebuffer({&tex[M0], &tex[M1], &tex[M2], &tex[M3]}, nullptr));
    fb.push_back(framebuffer({&tex[RB], &tex[GB], &tex[FB]}, nullptr));
    fb.push_back(framebuffer({&tex[RA], &tex[GA], &tex[FA]}, nullptr));
    width = w;
    height = h;
  }
};

PointPssPassesMethod::PointPssPassesMethod(const PointPssModel& model, Counters counters)
    : p_(std::make_unique<Passes>()), params_(model.params), counters_(std::move(counters)) {
  if (model.grid.points.size() >= (std::size_t(1) << 24))
    throw std::invalid_argument("--point-pss passes: at most 16,777,215 points (" + std::to_string(model.grid.points.size()) +
                                " given; the grid version has no such bound)");
  points_ = GLsizei(model.grid.points.size());
  glNamedBufferStorage(p_->points.id(), GLsizeiptr(std::max<std::size_t>(1, model.grid.points.size()) * sizeof(glm::vec4)),
                       model.grid.points.data(), 0);
  glNamedBufferStorage(p_->fits.id(), GLsizeiptr(std::max<std::size_t>(3, model.fits.size()) * sizeof(glm::vec4)),
                       model.fits.data(), 0);
  const std::int32_t none[4] = {0, 0, 0, 0};
  glNamedBufferStorage(p_->dummy.id(), sizeof none, none, 0);
  for (Program* prog : {&p_->intersect, &p_->covariance, &p_->normals, &p_->system, &p_->solve, &p_->resolve}) {
    prog->set("uPgOrigin", glm::vec3(model.grid.origin));
    prog->set("uPgCell", float(model.grid.cell));
    prog->set("uPgDims", model.grid.dims);
    prog->set("uPointH", float(params_.h));
    prog->set("uPointBall", float(params_.ballRadius));
    prog->set("uPointIterations", params_.iterations);
    prog->set("uPointTolerance", float(kernel::POINT_EPSILON * params_.h));
    prog->set("uDiscRadius", float(kernel::POINT_NEIGHBOUR_RADIUS * params_.h));
  }
  p_->intersect.set("uDiscRadius", float(params_.ballRadius));
  checkGlError("point PSS passes set-up");
}

PointPssPassesMethod::~PointPssPassesMethod() = default;

void PointPssPassesMethod::draw(const FrameTargets& targets) {
  Passes& p = *p_;
  p.resize(targets.width(), targets.height());
  auto& t = p.tex;
  auto& f = p.fb;
  glViewport(0, 0, targets.width(), targets.height());
  glBindVertexArray(p.vao.id());
  glDisable(GL_CULL_FACE);
  // The grid provider's buffers: the points and quadrics; the cell lists are not read here.
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, p.points.id());
  for (GLuint b : {4u, 5u, 6u}) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, b, p.dummy.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, p.fits.id());

  // Intersection: discs of radius b, nearest by the depth test.
  glBindFramebuffer(GL_FRAMEBUFFER, f[Passes::F_INTERSECT].id());
  clearColours(f[Passes::F_INTERSECT], 4);
  const float one = 1.0f;
  glClearNamedFramebufferfv(f[Passes::F_INTERSECT].id(), GL_DEPTH, 0, &one);
  clearColours(f[Passes::F_SOLVE_BA], 3);  // FA: no normal yet
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  p.intersect.use();
  p.intersect.validate();
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, points_);
  // RA, GA, FA hold the rays' state now; each projection reads one set and writes the other.
  glBindFramebuffer(GL_FRAMEBUFFER, f[Passes::F_SOLVE_AB].id());
  clearColours(f[Passes::F_SOLVE_AB], 3);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  bool inA = true;
  for (int it = 0; it < params_.iterations; ++it) {
    const Texture& R = inA ? t[Passes::RA] : t[Passes::RB];
    const Texture& G = inA ? t[Passes::GA] : t[Passes::GB];
    const Texture& F = inA ? t[Passes::FA] : t[Passes::FB];
    // Covariance: discs of radius 2h, additive.
    glBindFramebuffer(GL_FRAMEBUFFER, f[Passes::F_COVARIANCE].id());
    clearColours(f[Passes::F_COVARIANCE], 3);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glBlendEquation(GL_FUNC_ADD);
    bindTextures({&R});
    p.covariance.use();
    p.covariance.validate();
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, points_);
    // Normals.
    glDisable(GL_BLEND);
    glBindFramebuffer(GL_FRAMEBUFFER, f[Passes::F_NORMAL].id());
    bindTextures({&R, &t[Passes::C0], &t[Passes::C1], &t[Passes::C2], &G});
    p.normals.use();
    p.normals.validate();
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // The polynomial system: discs of radius 2h, additive.
    glBindFramebuffer(GL_FRAMEBUFFER, f[Passes::F_SYSTEM].id());
    clearColours(f[Passes::F_SYSTEM], 4);
    glEnable(GL_BLEND);
    bindTextures({&R, &t[Passes::NRM]});
    p.system.use();
    p.system.validate();
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, points_);
    // Solve and project into the other set.
    glDisable(GL_BLEND);
    glBindFramebuffer(GL_FRAMEBUFFER, f[inA ? Passes::F_SOLVE_AB : Passes::F_SOLVE_BA].id());
    bindTextures({&R, &t[Passes::R0], &t[Passes::NRM], &t[Passes::M0], &t[Passes::M1], &t[Passes::M2], &t[Passes::M3], &G, &F});
    p.solve.use();
    p.solve.validate();
    glDrawArrays(GL_TRIANGLES, 0, 3);
    inA = !inA;
  }
  // Resolve into the frame's targets, with their depth test.
  targets.bindExtraction();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  bindTextures({inA ? &t[Passes::RA] : &t[Passes::RB], &t[Passes::R0], &t[Passes::N0], inA ? &t[Passes::FA] : &t[Passes::FB]});
  p.resolve.use();
  p.resolve.validate();
  glDrawArrays(GL_TRIANGLES, 0, 3);
  for (GLuint i = 0; i < 9; ++i) glBindTextureUnit(i, 0);
  checkGlError("point PSS passes");
}

}  // namespace isopoint::gpu
