// GL tests: run headless on OSMesa (llvmpipe); the CPU reference is the oracle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <vector>

#include "app/render_command.h"
#include "core/camera.h"
#include "core/kernel_constants.h"
#include "core/shapes.h"
#include "core/shading.h"
#include "gpu/camera_block.h"
#include "gpu/depth_pyramid.h"
#include "gpu/point_rule.h"
#include "gpu/program.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;

namespace {

gpu::Context& context() { return test::headlessContext(); }

RenderSettings settings(int size, const std::string& method, const std::string& backend) {
  RenderSettings s;
  s.width = s.height = size;
  s.method = method;
  s.backend = backend;
  s.countFragments = true;
  // GPU against CPU at f32 (the CPU reads the grid itself); the other precisions: EveryTexturePrecisionRenders.
  s.precision = gpu::TexturePrecision::F32;
  return s;
}

}  // namespace

TEST(GpuContext, OsMesaGivesOpenGL45WithLegacyPoints) {
  EXPECT_FALSE(context().renderer().empty());
  EXPECT_NE(context().version().find("4.5"), std::string::npos) << context().version();
  EXPECT_TRUE(gpu::legacyPointsAvailable()) << "a compatibility profile, for the spline mode's GL points";
}

// gpu/point_rule.h: points of an integer size d cover, by either rule, the d x d pixels whose
// centres lie within d/2 of the vertex along both axes (away from ties at a pixel's edge).
TEST(PointRule, IntegerSizedPointsCoverTheSamePixelsByEitherRule) {
  (void)context();
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "isopoint_point_rule_shaders";
  fs::create_directories(dir / "shaders");
  std::ofstream(dir / "shaders" / "point.vert") << "layout(location = 0) in vec2 aPixel;\nuniform float uSize;\n"
                                                 "void main() { gl_Position = vec4(aPixel / 128.0 * 2.0 - 1.0, 0.0, 1.0); gl_PointSize = uSize; }\n";
  std::ofstream(dir / "shaders" / "point.frag") << "out vec4 colour;\nvoid main() { colour = vec4(1.0); }\n";
  setenv("ISOPOINT_SHARE", dir.c_str(), 1);
  gpu::Program program({{GL_VERTEX_SHADER, {"point.vert"}}, {GL_FRAGMENT_SHADER, {"point.frag"}}}, {}, {"uSize"});
  unsetenv("ISOPOINT_SHARE");
  constexpr int kSize = 128, kCell = 16;
  GLuint texture = 0, framebuffer = 0, vao = 0, buffer = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &texture);
  glTextureStorage2D(texture, 1, GL_RGBA8, kSize, kSize);
  glCreateFramebuffers(1, &framebuffer);
  glNamedFramebufferTexture(framebuffer, GL_COLOR_ATTACHMENT0, texture, 0);
  glCreateVertexArrays(1, &vao);
  glCreateBuffers(1, &buffer);
  // One point in the middle of each 16-pixel cell, its fraction kept 0.1 from a tie: a pixel's
  // edge for odd sizes, its centre for even ones.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> away(0.1f, 0.4f);
  std::vector<glm::vec2> points;
  for (int y = 0; y < kSize / kCell; ++y)
    for (int x = 0; x < kSize / kCell; ++x) {
      glm::vec2 f(away(rng) + (rng() % 2 ? 0.5f : 0.0f), away(rng) + (rng() % 2 ? 0.5f : 0.0f));
      points.push_back(glm::vec2(x * kCell + kCell / 2, y * kCell + kCell / 2) + f);
    }
  glNamedBufferData(buffer, GLsizeiptr(points.size() * sizeof(glm::vec2)), points.data(), GL_STATIC_DRAW);
  glVertexArrayVertexBuffer(vao, 0, buffer, 0, sizeof(glm::vec2));
  glEnableVertexArrayAttrib(vao, 0);
  glVertexArrayAttribFormat(vao, 0, 2, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao, 0, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, kSize, kSize);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_PROGRAM_POINT_SIZE);
  program.use();
  glBindVertexArray(vao);
  std::vector<std::uint8_t> rgba(std::size_t(kSize) * kSize * 4);
  for (gpu::PointRule rule : {gpu::PointRule::Sprite, gpu::PointRule::Legacy})
    for (int d = 1; d <= 7; ++d) {
      SCOPED_TRACE(std::to_string(d) + (rule == gpu::PointRule::Sprite ? " sprite" : " legacy"));
      const float clear[4] = {0, 0, 0, 0};
      glClearNamedFramebufferfv(framebuffer, GL_COLOR, 0, clear);
      program.set("uSize", float(d));
      gpu::usePointRule(rule);
      glDrawArrays(GL_POINTS, 0, GLsizei(points.size()));
      glGetTextureImage(texture, 0, GL_RGBA, GL_UNSIGNED_BYTE, GLsizei(rgba.size()), rgba.data());
      std::size_t wrong = 0, covered = 0;
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          const glm::vec2 p = points[std::size_t((y / kCell) * (kSize / kCell) + x / kCell)];
          const bool expected = std::abs(x + 0.5f - p.x) < 0.5f * float(d) && std::abs(y + 0.5f - p.y) < 0.5f * float(d);
          const bool drawn = rgba[(std::size_t(y) * kSize + x) * 4] > 127;
          wrong += expected != drawn, covered += drawn;
        }
      EXPECT_EQ(wrong, 0u);
      EXPECT_EQ(covered, points.size() * std::size_t(d * d));
    }
  gpu::usePointRule(gpu::PointRule::Legacy);
  glDisable(GL_PROGRAM_POINT_SIZE);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glDeleteBuffers(1, &buffer);
  glDeleteVertexArrays(1, &vao);
  glDeleteFramebuffers(1, &framebuffer);
  glDeleteTextures(1, &texture);
}

// ctest runs every test in its own process: the GL loader's pointers belong to one context kind.
TEST(GpuContext, EglSurfacelessStartsWhereAvailable) {
  std::unique_ptr<gpu::Context> egl;
  try {
    egl = gpu::createHeadlessContext(gpu::ContextKind::Egl);
  } catch (const gpu::ContextError& e) {
    GTEST_SKIP() << "EGL not available here: " << e.what();
  }
  EXPECT_FALSE(egl->renderer().empty());
  RenderRun run = renderGrid(makeSynthetic("synthetic:sphere,n=32"), settings(48, "predictor", "gpu"), egl.get());
  EXPECT_GT(run.hitPixels, 300u);
}

// The slice passes (the cell scheme's twins: cell_scheme_test.cpp).
TEST(GpuAgreesWithCpu, SameHitsPositionsAndNormalsOnASphere) {
  Grid grid = makeSynthetic("synthetic:sphere,n=40");
  for (const char* m : {"predictor", "pss"}) {
    RenderSettings gs = settings(72, m, "gpu"), cs = settings(72, m, "cpu");
    gs.pss.scheme = cs.pss.scheme = PssScheme::Slices;
    RenderRun gpuRun = renderGrid(grid, gs, &context());
    RenderRun cpuRun = renderGrid(grid, cs);
    const HitImage &g = gpuRun.hits, &c = cpuRun.hits;
    int differ = 0, both = 0;
    double worstPos = 0, worstAngle = 0;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        if (g.hit(x, y) != c.hit(x, y)) {
          ++differ;
          continue;
        }
        if (!g.hit(x, y)) continue;
        ++both;
        std::size_t i = std::size_t(y) * g.width + x;
        worstPos = std::max(worstPos, double(glm::length(glm::vec3(g.position[i]) - glm::vec3(c.position[i]))));
        double cosine = glm::dot(glm::vec3(g.normal[i]), glm::vec3(c.normal[i]));
        worstAngle = std::max(worstAngle, std::acos(std::min(cosine, 1.0)) * 180 / M_PI);
      }
    // Stated tolerance: float vs double may flip a pixel at the silhouette; where both hit, the
    // same slice point is accepted, so positions agree to float rounding and normals to 0.5 deg.
    EXPECT_GT(both, 1000);
    EXPECT_LE(differ, both / 100) << "method " << m;
    EXPECT_LT(worstPos, 0.02) << "method " << m;
    EXPECT_LT(worstAngle, 0.5) << "method " << m;
    // The counting pass counts what the timed pass shaded: the same numbers as the CPU's walk.
    const double cpuCandidates = double(cpuRun.counter("candidates"));
    EXPECT_NEAR(double(gpuRun.counter("candidates")), cpuCandidates, 0.01 * cpuCandidates + 5);
    EXPECT_EQ(gpuRun.counter("hits"), gpuRun.hitPixels);
    EXPECT_GT(gpuRun.counter("generated"), gpuRun.counter("candidates"));
  }
}

TEST(GpuSphere, BothMethodsCoverTheSphereWithoutNaNUpToNoise005) {
  for (const char* noise : {"0", "0.05"}) {
    Grid grid = makeSynthetic(std::string("synthetic:sphere,n=64,noise=") + noise);
    for (const char* m : {"predictor", "pss"}) {
      RenderRun run = renderGrid(grid, settings(128, m, "gpu"), &context());
      ASSERT_TRUE(run.error);
      EXPECT_GE(run.error->coverage, 0.99) << "noise " << noise << " method " << m;
      EXPECT_EQ(run.nanPixels, 0u);
      EXPECT_LE(run.error->maxVox, 1.0) << "noise " << noise << " method " << m;
      EXPECT_LT(run.error->rmsVox, 0.1);
    }
  }
}

TEST(GpuSphere, EveryTexturePrecisionRenders) {
  Grid grid = makeSynthetic("synthetic:sphere,n=48");
  for (gpu::TexturePrecision p : {gpu::TexturePrecision::U8, gpu::TexturePrecision::F16}) {
    RenderSettings s = settings(64, "predictor", "gpu");
    s.precision = p;
    RenderRun run = renderGrid(grid, s, &context());
    ASSERT_TRUE(run.error) << gpu::precisionName(p);
    EXPECT_EQ(run.nanPixels, 0u) << gpu::precisionName(p);
    EXPECT_GE(run.error->coverage, 0.98) << gpu::precisionName(p);
    EXPECT_LT(run.error->rmsVox, 0.2) << gpu::precisionName(p);
  }
}

TEST(GpuHardCases, IsoOutsideTheRangeIsAnEmptyImageWithANote) {
  RenderSettings s = settings(48, "pss", "gpu");
  s.iso = 7.0;
  RenderRun run = renderGrid(makeSynthetic("synthetic:sphere,n=32"), s, &context());
  EXPECT_EQ(run.hitPixels, 0u);
  ASSERT_FALSE(run.notes.empty());
  EXPECT_NE(run.notes[0].find("outside the value range"), std::string::npos);
}

TEST(GpuHardCases, PlaneAndPlateauAndThinShellAndAnisotropy) {
  RenderSettings s = settings(64, "pss", "gpu");
  // Axis-aligned plane z = 10.3: every hit on it, normal +-z.
  Grid plane = test::gridFrom({24, 24, 24}, glm::dvec3(1.0), [](const glm::dvec3& p) { return ctProfile(p.z - 10.3, 1.0); });
  s.iso = 0.5;
  s.camera.elevationDeg = 60;
  RenderRun pr = renderGrid(plane, s, &context());
  EXPECT_GT(pr.hitPixels, 500u);
  EXPECT_EQ(pr.nanPixels, 0u);
  for (std::size_t i = 0; i < pr.hits.position.size(); ++i) {
    if (pr.hits.position[i].w < 0.5f) continue;
    ASSERT_NEAR(pr.hits.position[i].z, 10.3, 0.08);  // epsilon (0.05) plus the measured plane bias
    ASSERT_NEAR(std::abs(pr.hits.normal[i].z), 1.0, 1e-3);
  }
  // Plateau: no gradient anywhere, a clean empty image.
  Grid flat = test::gridFrom({16, 16, 16}, glm::dvec3(1.0), [](const glm::dvec3&) { return 0.5; });
  RenderRun fr = renderGrid(flat, s, &context());
  EXPECT_EQ(fr.hitPixels, 0u);
  EXPECT_EQ(fr.nanPixels, 0u);
  // Thin shell (1.2 voxels): hits on the outside of it.
  glm::dvec3 c(15.5);
  Grid shell = test::gridFrom({32, 32, 32}, glm::dvec3(1.0), [&](const glm::dvec3& p) {
    return ctProfile(std::abs(glm::length(p - c) - 10.0) - 0.6, 0.6);
  });
  s.iso = 0.3;
  RenderRun sr = renderGrid(shell, s, &context());
  EXPECT_GT(sr.hitPixels, 300u);
  EXPECT_EQ(sr.nanPixels, 0u);
  // Iso 0.3 crosses the shell's profile at radii 10.6 + d and 9.4 - d, Phi(-d / 0.6) = 0.3
  // (d = 0.6 x 0.5244 = 0.3146). Seen from outside, every pixel's ray that meets the shell meets
  // the outer wall first: its hit should be the ray's entry into the sphere of radius `outer`.
  // The paper's fit sees both walls inside one window, fails epsilon and goes on (measured at 64²
  // with voxel fit points: 0.214 of these pixels on the wall they meet first); the crossings that
  // face the current normal see the near wall alone (measured: 688 of 688, at most 0.158 voxel
  // off it). Every hit lies on its pixel's ray and on a true wall, never between them.
  const double outer = 10.6 + 0.6 * 0.5244005127080407, inner = 9.4 - 0.6 * 0.5244005127080407;
  const Camera cam(s.camera, shell.boxMin(), shell.boxMax(), sr.hits.width, sr.hits.height);
  std::size_t shellPixels = 0, atEntry = 0, onInner = 0, shellHits = 0;
  double worstEntry = 0;
  for (int y = 0; y < sr.hits.height; ++y)
    for (int x = 0; x < sr.hits.width; ++x) {
      const Ray ray = cam.ray(x, y);
      const glm::dvec3 oc = ray.origin - c;
      const double b = glm::dot(oc, ray.dir), disc = b * b - (glm::dot(oc, oc) - outer * outer);
      // Pixels whose ray passes the sphere of radius `outer` by more than a voxel: the shell is
      // clearly in view (the silhouette itself is left out, as the sampled profile rounds it).
      const bool meets = disc > 0 && std::sqrt(glm::dot(oc, oc) - b * b) < outer - 1.0;
      shellPixels += meets;
      if (!sr.hits.hit(x, y)) continue;
      const glm::dvec3 hit(sr.hits.position[std::size_t(y) * sr.hits.width + x]);
      // A ray that grazes the fits' surface at the silhouette without crossing it shows the surface
      // point beside its closest approach (cellScanHit), at most CELL_GRAZE of the largest shift
      // (1 voxel here) off the ray; where the shell is clearly in view the hit is on the ray.
      const double offRay = glm::length(glm::cross(hit - ray.origin, ray.dir));
      ASSERT_LT(offRay, meets ? 0.01 : kernel::CELL_GRAZE * 1.0) << "hit off its pixel's ray at " << x << "," << y;
      const double radius = glm::length(hit - c);
      ASSERT_LT(std::min(std::abs(radius - outer), std::abs(radius - inner)), 0.3) << "between the walls: " << radius;
      if (!meets) continue;
      ++shellHits;
      const double fromEntry = glm::length(hit - (ray.origin + (-b - std::sqrt(disc)) * ray.dir));
      if (fromEntry < 0.9) {  // the next wall along any ray is at least 1.83 voxels further
        ++atEntry;
        worstEntry = std::max(worstEntry, std::abs(radius - outer));
      } else {
        onInner += std::abs(radius - inner) < 0.3;
      }
    }
  std::printf("thin shell: %zu shell pixels, %zu hits: %zu on the wall they meet first (worst %.3f voxel off it), "
              "%zu on an inner wall\n", shellPixels, shellHits, atEntry, worstEntry, onInner);
  ASSERT_GT(shellPixels, 500u);
  EXPECT_GE(double(atEntry) / double(shellPixels), 0.99) << "pixels show a wall behind the one their ray meets first";
  EXPECT_LT(worstEntry, 0.2);
  // Anisotropic 1 x 1 x 2 mm sphere against its truth.
  s.iso.reset();
  RenderRun ar = renderGrid(makeSynthetic("synthetic:sphere,n=40,radius=12,sz=2,blur=2"), s, &context());
  ASSERT_TRUE(ar.error);
  EXPECT_GE(ar.error->coverage, 0.99);
  EXPECT_LT(ar.error->rmsVox, 0.1);
}

TEST(DepthPyramid, EachTexelIsTheFarthestHitOfItsBlockAtEveryLevel) {
  // Against the same maxima taken on the CPU over the pixels each texel stands for: a size that is
  // no whole number of tiles (texels past the window's edge hold the empty value), a third of the
  // pixels without a hit.
  context();
  const int width = 83, height = 45;
  const Camera camera(CameraSpec{}, glm::dvec3(0.0), glm::dvec3(10.0), width, height);
  gpu::CameraUniforms uniforms;
  uniforms.update(camera);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> coordinate(0.0f, 10.0f), chance(0.0f, 1.0f);
  std::vector<glm::vec4> positions(std::size_t(width * height));
  for (glm::vec4& p : positions) p = chance(rng) < 0.33f ? glm::vec4(0.0f) : glm::vec4(coordinate(rng), coordinate(rng), coordinate(rng), 1.0f);
  gpu::Texture position = gpu::renderTarget2D(GL_RGBA32F, width, height);
  glTextureSubImage2D(position.id(), 0, 0, 0, width, height, GL_RGBA, GL_FLOAT, positions.data());
  for (const float empty : {-3.0e38f, 3.0e38f}) {
    gpu::DepthPyramid pyramid;
    pyramid.build(position, width, height, empty);
    const int block = gpu::DepthPyramid::kBlock;
    ASSERT_EQ(pyramid.levels(), 5);
    ASSERT_EQ(pyramid.baseWidth(), 32);   // two 64-pixel tiles across 83 pixels
    ASSERT_EQ(pyramid.baseHeight(), 16);  // one down 45
    for (int level = 0; level < pyramid.levels(); ++level) {
      const int w = pyramid.baseWidth() >> level, h = pyramid.baseHeight() >> level;
      std::vector<float> got(std::size_t(w * h));
      glGetTextureImage(pyramid.texture().id(), level, GL_RED, GL_FLOAT, GLsizei(got.size() * sizeof(float)), got.data());
      std::vector<float> expected(got.size(), empty);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
          const glm::vec4& p = positions[std::size_t(y * width + x)];
          const float depth = p.w > 0.5f ? float(glm::dot(glm::dvec3(p) - camera.eye(), camera.forward())) : empty;
          float& e = expected[std::size_t(((y / block) >> level) * w + ((x / block) >> level))];
          e = std::max(e, depth);
        }
      for (int t = 0; t < w * h; ++t)
        EXPECT_NEAR(got[std::size_t(t)], expected[std::size_t(t)], 1e-4f * std::abs(expected[std::size_t(t)])) << level << " " << t % w << " " << t / w;
    }
  }
}

TEST(ShaderProgram, InterfaceIsChecked) {
  (void)context();
  gpu::Program p({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "shade.frag"}}}, {},
                 {"uBaseColour", "uBackground"});
  EXPECT_THROW(p.set("uNoSuchThing", 1.0f), gpu::ShaderError);
  try {
    p.validate();
    FAIL() << "validate() passed with unset uniforms";
  } catch (const gpu::ShaderError& e) {
    EXPECT_NE(std::string(e.what()).find("was never set"), std::string::npos);
  }
}

TEST(ShaderProgram, ACameraBlockUnlikeTheCppLayoutIsRefused) {
  (void)context();
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / "isopoint_block_shaders";
  fs::create_directories(dir / "shaders");
  std::ofstream(dir / "shaders" / "short_block.frag")
      << "layout(std140, binding = 0) uniform CameraBlock { mat4 uViewProj; vec3 uEye; };\n"
         "out vec4 c;\nvoid main() { c = uViewProj * vec4(uEye, 1.0); }\n";
  setenv("ISOPOINT_SHARE", dir.c_str(), 1);
  try {
    gpu::Program p({{GL_FRAGMENT_SHADER, {"short_block.frag"}}}, {}, {});
    FAIL() << "a CameraBlock of 80 bytes was accepted";
  } catch (const gpu::ShaderError& e) {
    EXPECT_NE(std::string(e.what()).find("CameraBlock has 80 bytes"), std::string::npos) << e.what();
  }
  unsetenv("ISOPOINT_SHARE");
}

TEST(ShaderProgram, CompileErrorNamesTheFileAndCarriesTheLog) {
  (void)context();
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / "isopoint_bad_shaders";
  fs::create_directories(dir / "shaders");
  std::ofstream(dir / "shaders" / "broken.frag") << "void main() { this is not glsl; }\n";
  setenv("ISOPOINT_SHARE", dir.c_str(), 1);
  try {
    gpu::Program p({{GL_FRAGMENT_SHADER, {"broken.frag"}}}, {}, {});
    FAIL() << "a broken shader compiled";
  } catch (const gpu::ShaderError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("broken.frag"), std::string::npos);
    EXPECT_NE(what.find("compile failed"), std::string::npos);
    EXPECT_GT(what.size(), 60u);  // carries the info log
  }
  unsetenv("ISOPOINT_SHARE");
  fs::remove_all(dir);
}

TEST(Raycast, GpuAgreesWithCpuAndHitsTheSphere) {
  Grid grid = makeSynthetic("synthetic:sphere,n=48");
  RenderSettings s = settings(96, "predictor", "gpu");
  s.method = "raycast";
  RenderRun g = renderGrid(grid, s, &context());
  s.backend = "cpu";
  RenderRun c = renderGrid(grid, s);
  ASSERT_TRUE(g.error && c.error);
  EXPECT_GE(g.error->coverage, 0.999);
  EXPECT_LT(g.error->rmsVox, 0.03);
  EXPECT_EQ(g.nanPixels, 0u);
  std::size_t differ = 0;
  double worst = 0;
  for (std::size_t i = 0; i < g.hits.position.size(); ++i) {
    bool a = g.hits.position[i].w > 0.5f, b = c.hits.position[i].w > 0.5f;
    if (a != b) {
      ++differ;
      continue;
    }
    if (a) worst = std::max(worst, double(glm::length(glm::vec3(g.hits.position[i]) - glm::vec3(c.hits.position[i]))));
  }
  EXPECT_LE(differ, g.hitPixels / 100);
  EXPECT_LT(worst, 0.01);
}

TEST(Raycast, GpuNormalsAreTheCpusSobelGradientUpToTheBoxFaces) {
  // The ray caster's texture holds values only and the shader computes the gradient at each hit
  // (volume_texture.glsl sobelGradientAtIndex): it must be the CPU twin's trilinear blend of
  // sobelGradient, one-sided differences on the border voxels included. A sphere larger than the
  // box on anisotropic voxels puts hits on every face's border layer.
  Grid grid = makeSynthetic("synthetic:sphere,n=40,radius=23,sz=1.6");
  RenderSettings s = settings(96, "predictor", "gpu");
  s.method = "raycast";
  s.precision = gpu::TexturePrecision::F32;  // the CPU twin reads the float grid
  RenderRun g = renderGrid(grid, s, &context());
  s.backend = "cpu";
  RenderRun c = renderGrid(grid, s);
  std::size_t both = 0, nearFace = 0;
  double worst = 0, worstNearFace = 0;
  const glm::dvec3 lo = grid.boxMin(), hi = grid.boxMax();
  for (std::size_t i = 0; i < g.hits.position.size(); ++i) {
    if (!(g.hits.position[i].w > 0.5f && c.hits.position[i].w > 0.5f)) continue;
    ++both;
    const double angle = std::acos(std::min(1.0, double(glm::dot(glm::vec3(g.hits.normal[i]), glm::vec3(c.hits.normal[i]))))) * 180.0 / M_PI;
    worst = std::max(worst, angle);
    const glm::dvec3 p(glm::vec3(g.hits.position[i]));
    const glm::dvec3 toFace = glm::min(p - lo, hi - p) / grid.spacing;
    const bool onBorderLayer = std::min(toFace.x, std::min(toFace.y, toFace.z)) < 1.0;
    nearFace += onBorderLayer;
    worstNearFace = std::max(worstNearFace, onBorderLayer ? angle : 0.0);
  }
  EXPECT_GT(both, 2000u);
  EXPECT_GT(nearFace, 50u);
  EXPECT_LT(worst, 0.2);
  EXPECT_LT(worstNearFace, 0.2);
}

TEST(Raycast, SmoothingHelpsUnderNoise) {
  Grid grid = makeSynthetic("synthetic:sphere,n=48,noise=0.05");
  RenderSettings s = settings(96, "predictor", "gpu");
  s.method = "raycast";
  const RenderRun plainRun = renderGrid(grid, s, &context());
  s.smooth = true;
  const RenderRun smoothRun = renderGrid(grid, s, &context());
  ASSERT_TRUE(plainRun.error && smoothRun.error);
  EXPECT_GE(smoothRun.error->coverage, 0.99);  // not fewer pixels: the same sphere, less noise
  EXPECT_LT(smoothRun.error->rmsVox, 0.8 * plainRun.error->rmsVox);
}

TEST(GpuHardCases, NanAndInfVoxelsAreReplacedAndNeverReachAPixel) {
  Grid grid = makeSynthetic("synthetic:sphere,n=40");
  for (std::size_t i = 0; i < grid.values.size(); i += 97) grid.values[i] = (i / 97) % 3 == 0 ? NAN : ((i / 97) % 3 == 1 ? INFINITY : -INFINITY);
  RenderRun run = renderGrid(grid, settings(64, "pss", "gpu"), &context());
  EXPECT_GT(run.nonFiniteVoxels, 100u);
  EXPECT_EQ(run.nanPixels, 0u);
  ASSERT_FALSE(run.notes.empty());
  EXPECT_NE(run.notes[0].find("NaN/Inf"), std::string::npos);
  ASSERT_TRUE(run.error);
  EXPECT_GE(run.error->coverage, 0.95);
  for (const glm::vec4& c : run.hits.normal) ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z));
}

TEST(MeshBaseline, VolumeToMeshDrawsTheSphere) {
  RenderSettings s = settings(96, "predictor", "gpu");
  s.method = "mesh";
  RenderRun run = renderGrid(makeSynthetic("synthetic:sphere,n=48"), s, &context());
  ASSERT_TRUE(run.error);
  EXPECT_GT(run.meshTriangles, 1000u);
  EXPECT_GE(run.error->coverage, 0.995);
  EXPECT_LT(run.error->rmsVox, 0.05);
  EXPECT_LT(run.error->normalMeanDeg, 2.0);
  EXPECT_EQ(run.nanPixels, 0u);
  EXPECT_GT(run.timingsMs.at("mesh"), 0.0);
  s.backend = "cpu";
  EXPECT_THROW((void)renderGrid(makeSynthetic("synthetic:sphere,n=24"), s), std::invalid_argument);
}

TEST(GpuHardCases, CubeCornerCoplanarLayerAndHundredthMillimetreOnBothBackends) {
  for (const char* backend : {"cpu", "gpu"}) {
    SCOPED_TRACE(backend);
    // Sharp cube seen corner-on: hits within 0.45 voxel. The sampled profile (blur 1 voxel) rounds
    // the edges for every method, so silhouette pixels of the sharp truth are lost: the ray caster
    // covers 0.955 of them at 256², the PSS 0.951 (README, weak spots).
    RenderSettings s = settings(64, "pss", backend);
    s.camera.azimuthDeg = 45;
    s.camera.elevationDeg = 35.26;
    RenderRun cube = renderGrid(makeSynthetic("synthetic:cube,n=32"), s, &context());
    ASSERT_TRUE(cube.error);
    EXPECT_EQ(cube.nanPixels, 0u);
    EXPECT_GE(cube.error->coverage, 0.94);
    EXPECT_LT(cube.error->maxVox, 0.45);
    // Coplanar weighted layer (the staircase 0 | 1 | 2 of the CPU test) seen from above.
    Grid stairs = test::gridFrom({20, 20, 20}, glm::dvec3(1.0), [](const glm::dvec3& p) {
      return p.z < 9.5 ? 0.0 : p.z < 10.5 ? 1.0 : 2.0;
    });
    stairs.nominalMin = 0;
    stairs.nominalMax = 2;
    RenderSettings top = settings(48, "pss", backend);
    top.iso = 1.0;
    top.pss.kappa = 0.003;
    top.camera.elevationDeg = 70;
    RenderRun layer = renderGrid(stairs, top, &context());
    EXPECT_EQ(layer.nanPixels, 0u);
    EXPECT_GT(layer.hitPixels, 400u);
    for (std::size_t i = 0; i < layer.hits.position.size(); ++i)
      if (layer.hits.position[i].w > 0.5f) ASSERT_NEAR(layer.hits.position[i].z, 10.0, 0.08);
    // A 0.01 mm grid renders the unit-spacing image: same pixels hit, error the same in voxels.
    RenderSettings sp = settings(48, "pss", backend);
    RenderRun unit = renderGrid(makeSynthetic("synthetic:sphere,n=40"), sp, &context());
    RenderRun tiny = renderGrid(makeSynthetic("synthetic:sphere,n=40,sx=0.01,sy=0.01,sz=0.01"), sp, &context());
    ASSERT_TRUE(unit.error && tiny.error);
    EXPECT_EQ(tiny.nanPixels, 0u);
    EXPECT_NEAR(double(tiny.hitPixels), double(unit.hitPixels), 0.01 * unit.hitPixels);
    EXPECT_NEAR(tiny.error->rmsVox, unit.error->rmsVox, 0.005);
  }
}

TEST(Shading, CurvatureOfASphereAndADirectionalLightAgreeOnBothBackends) {
  const char* spec = "synthetic:sphere,n=48";  // radius 16 voxels
  RenderSettings s = settings(96, "pss", "cpu");
  s.shading.colourMap = ColourMap::Curvature;
  s.shading.lightAzimuthDeg = 40;
  s.shading.lightElevationDeg = 20;
  RenderRun cpu = renderGrid(makeSynthetic(spec), s, &context());
  // The screen-space mean curvature of a sphere is 1/R wherever both neighbours hit.
  std::vector<float> h;
  for (int y = 0; y < cpu.hits.height; ++y)
    for (int x = 0; x < cpu.hits.width; ++x)
      if (cpu.hits.hit(x, y)) h.push_back(screenCurvature(cpu.hits, x, y));
  ASSERT_GT(h.size(), 1000u);
  std::nth_element(h.begin(), h.begin() + long(h.size() / 2), h.end());
  EXPECT_NEAR(h[h.size() / 2], 1.0 / 16.0, 0.1 / 16.0);
  s.backend = "gpu";
  RenderRun gpu = renderGrid(makeSynthetic(spec), s, &context());
  ASSERT_EQ(cpu.rgba.size(), gpu.rgba.size());
  std::size_t close = 0, hits = 0, moved = 0;
  RenderSettings plain = s;
  plain.shading = {};
  RenderRun head = renderGrid(makeSynthetic(spec), plain, &context());
  for (std::size_t i = 0; i < cpu.rgba.size(); i += 4) {
    if (cpu.rgba[i + 3] == 0) continue;
    ++hits;
    int d = 0, dHead = 0;
    for (int c = 0; c < 3; ++c) {
      d = std::max(d, std::abs(int(cpu.rgba[i + c]) - int(gpu.rgba[i + c])));
      dHead = std::max(dHead, std::abs(int(gpu.rgba[i + c]) - int(head.rgba[i + c])));
    }
    close += d <= 3;
    moved += dHead > 10;
  }
  EXPECT_GE(double(close) / double(hits), 0.97);  // silhouette pixels differ where the hits do
  EXPECT_GT(double(moved) / double(hits), 0.5);   // the light and tint changed the picture
}

// Issue 12: on real volumes the PSS (with its fallback) covers what the ray caster shows. Same
// iso, camera and size; >= 99.5 % of the ray caster's hit pixels are PSS hit pixels too. The
// fallback's share of the PSS's hit pixels is printed (README, hard cases).
class RealDataCoverage : public ::testing::TestWithParam<std::tuple<const char*, double>> {};

TEST_P(RealDataCoverage, PssCoversTheRayCastersPixels) {
  const auto [file, iso] = GetParam();
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  const std::string path = data + "/volumes/" + file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const Grid grid = loadVolume(path, LoadOptions{});
  RenderSettings s = settings(128, "raycast", "gpu");
  s.countFragments = false;
  if (iso > 0) s.iso = iso;
  s.camera.azimuthDeg = 30;
  s.camera.elevationDeg = 20;
  const RenderRun raycast = renderGrid(grid, s, &context());
  s.method = "pss";
  const RenderRun pss = renderGrid(grid, s, &context());
  ASSERT_EQ(pss.hits.position.size(), raycast.hits.position.size());
  std::size_t rayHits = 0, both = 0, pssHits = 0, fallback = 0;
  for (std::size_t i = 0; i < pss.hits.position.size(); ++i) {
    const bool r = raycast.hits.position[i].w > 0.5f, p = pss.hits.position[i].w > 0.5f;
    rayHits += r;
    both += r && p;
    pssHits += p;
    fallback += p && pss.hits.normal[i].w > 0.5f;
  }
  std::printf("%s iso %s: ray caster %zu hit pixels, PSS %zu (%zu of them the fallback, %.4f), covering %.4f of the ray caster's\n",
              file, iso > 0 ? std::to_string(iso).c_str() : "default", rayHits, pssHits, fallback, double(fallback) / std::max<std::size_t>(1, pssHits),
              double(both) / std::max<std::size_t>(1, rayHits));
  ASSERT_GT(rayHits, 1000u) << "the camera does not see the surface";
  EXPECT_EQ(pss.nanPixels, 0u);
  EXPECT_GE(double(both) / double(rayHits), 0.995);
}

INSTANTIATE_TEST_SUITE_P(Shared, RealDataCoverage,
                         ::testing::Values(std::tuple{"headsq/quarter.nhdr", 500.0}, std::tuple{"headsq/quarter.nhdr", 1150.0},
                                           std::tuple{"tooth/tooth.nhdr", 0.0}, std::tuple{"engine/engine.nii.gz", 0.0},
                                           std::tuple{"mri_flair/FLAIR.nrrd", 0.0}),
                         [](const ::testing::TestParamInfo<std::tuple<const char*, double>>& info) {
                           std::string name = std::get<0>(info.param);
                           name = name.substr(0, name.find('/')) + (std::get<1>(info.param) > 0 ? std::to_string(int(std::get<1>(info.param))) : "");
                           return name;
                         });
