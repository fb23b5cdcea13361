// What CT and MRI users expect to see (issue 17): patient space and the anatomical views, framing
// that never crops, several surfaces composited by depth, colour by value and by label, and the
// overlays drawn into exports. Expectations are analytic (the anatomy's own geometry, ray-sphere
// tests, published colour map values) or a second computation (single-surface renders blended by
// hand, shadeCpu of the expected base colours).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "app/render_command.h"
#include "core/colour_maps.h"
#include "core/compositing.h"
#include "core/overlays.h"
#include "core/phantom.h"
#include "core/patient_space.h"
#include "core/shading.h"
#include "core/value_colouring.h"
#include "tests/test_support.h"
#include "volumes/colour_table.h"
#include "volumes/load.h"
#include "volumes/scenes.h"
#include "volumes/writers.h"

namespace isopoint {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

// ---- the anatomy: a head (a ball) with a nose on its anterior (+y, RAS) side -------------------

const glm::dvec3 kHeadCentre(12.0, -25.0, 40.0);  // RAS mm
constexpr double kHeadRadius = 20.0, kNoseRadius = 5.0;
const glm::dvec3 kNose = kHeadCentre + glm::dvec3(0.0, 21.0, 0.0);

// Positive inside; its zero set is the union of the two balls (exact distance outside them).
double anatomy(const glm::dvec3& p) {
  return std::max(kHeadRadius - glm::length(p - kHeadCentre), kNoseRadius - glm::length(p - kNose));
}

// The distance to that surface: exact outside the balls, a lower bound inside.
double distanceToAnatomy(const glm::dvec3& p) { return std::abs(anatomy(p)); }

glm::dmat3 rotation(double zDeg, double xDeg) {
  const double a = zDeg * kPi / 180, b = xDeg * kPi / 180;
  const glm::dmat3 rz(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1);
  const glm::dmat3 rx(1, 0, 0, 0, std::cos(b), std::sin(b), 0, -std::sin(b), std::cos(b));
  return rz * rx;
}

// The anatomy sampled on a 36^3 grid of 1.75 mm voxels whose index axes point along the columns
// of `directions` (RAS), centred on the head.
Grid anatomyGrid(const glm::dmat3& directions) {
  Grid g;
  g.dims = glm::ivec3(36);
  g.spacing = glm::dvec3(1.75);
  g.directions = directions;
  g.space = "RAS";
  const glm::dvec3 centre = kHeadCentre + glm::dvec3(0, 3, 0);
  g.origin = centre - directions * (glm::dvec3(17.5) * g.spacing);
  g.values.resize(g.voxelCount());
  for (int k = 0; k < 36; ++k)
    for (int j = 0; j < 36; ++j)
      for (int i = 0; i < 36; ++i)
        g.values[g.index(i, j, k)] = float(anatomy(g.origin + directions * (glm::dvec3(i, j, k) * g.spacing)));
  g.nominalMin = -20;
  g.nominalMax = 20;
  return g;
}

RenderSettings small(int w = 96, int h = 96) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  s.camera.fitDistance = true;
  s.iso = 0.0;
  return s;
}

struct WorldHits {
  std::vector<glm::dvec3> points;
};

WorldHits worldHits(const RenderRun& run) {
  WorldHits out;
  for (std::size_t i = 0; i < run.hits.position.size(); ++i) {
    if (run.hits.position[i].w < 0.5f) continue;
    glm::dvec3 p(run.hits.position[i]);
    if (run.patient) p = run.patient->frame.point(p);
    out.points.push_back(p);
  }
  return out;
}

std::size_t noseHits(const WorldHits& h) {
  std::size_t n = 0;
  for (const glm::dvec3& p : h.points) n += glm::length(p - kNose) < kNoseRadius + 0.6 && p.y > kHeadCentre.y + kHeadRadius;
  return n;
}

struct Frame {
  const char* name;
  glm::dmat3 directions;
};

std::vector<Frame> frames() {
  return {{"RAS", glm::dmat3(1.0)},
          {"LPS axes", glm::dmat3(glm::dvec3(-1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1))},
          {"oblique", rotation(30, 20)},
          {"left-handed oblique", rotation(-25, 15) * glm::dmat3(glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1))}};
}

TEST(PatientSpace, TheSameAnatomyLandsAtTheSamePlaceAndTheAnteriorViewSeesTheNose) {
  for (const Frame& f : frames()) {
    SCOPED_TRACE(f.name);
    RenderSettings s = small();
    s.camera.view = ViewPreset::Anterior;
    const RenderRun front = renderGrid(anatomyGrid(f.directions), s);
    s.camera.view = ViewPreset::Posterior;
    const RenderRun back = renderGrid(anatomyGrid(f.directions), s);
    ASSERT_TRUE(front.patient.has_value());
    EXPECT_EQ(front.patient->mirrored, glm::determinant(f.directions) < 0);
    const WorldHits a = worldHits(front), p = worldHits(back);
    ASSERT_GT(a.points.size(), 600u);
    ASSERT_GT(p.points.size(), 600u);
    double worst = 0;
    for (const WorldHits* h : {&a, &p})
      for (const glm::dvec3& q : h->points) worst = std::max(worst, distanceToAnatomy(q));
    EXPECT_LT(worst, 0.6) << "hits off the anatomy (mm)";
    EXPECT_GT(noseHits(a), 40u) << "the anterior view sees the nose";
    EXPECT_EQ(noseHits(p), 0u) << "the posterior view cannot";
    // The image centre looks along -A at the head's centre: it meets the nose's tip.
    const std::size_t centre = std::size_t(48) * 96 + 48;
    ASSERT_GT(front.hits.position[centre].w, 0.5f);
    const glm::dvec3 tip = front.patient->frame.point(glm::dvec3(front.hits.position[centre]));
    EXPECT_NEAR(tip.y, kNose.y + kNoseRadius, 0.8);
  }
}

TEST(PatientSpace, AnLpsNrrdFileRendersItsAnatomyWhereTheRasGridDoes) {
  // The file states LPS directions and origin: x and y negated from RAS.
  const glm::dmat3 ras = rotation(40, -10);
  const Grid g = anatomyGrid(ras);
  const fs::path dir = fs::temp_directory_path() / "isopoint_patient_view";
  fs::create_directories(dir);
  const fs::path raw = dir / "anatomy.raw", header = dir / "anatomy.nhdr";
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(g.values.data()), std::streamsize(g.values.size() * 4));
  const auto lps = [](const glm::dvec3& v) { return glm::dvec3(-v.x, -v.y, v.z); };
  std::ofstream h(header);
  h.precision(17);
  h << "NRRD0004\ntype: float\ndimension: 3\nsizes: 36 36 36\nendian: little\nencoding: raw\n"
    << "space: left-posterior-superior\nspace directions:";
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 d = lps(ras[a] * 1.75);
    h << " (" << d.x << "," << d.y << "," << d.z << ")";
  }
  const glm::dvec3 o = lps(g.origin);
  h << "\nspace origin: (" << o.x << "," << o.y << "," << o.z << ")\ndata file: anatomy.raw\n";
  h.close();
  RenderSettings s = small();
  s.input = header.string();
  Scene scene = loadScene(s.input, s.load, 0.0);
  const RenderRun run = renderScene(std::move(scene), s);  // the default view: anterior
  EXPECT_EQ(run.cameraSpec.view, ViewPreset::Anterior);
  const WorldHits w = worldHits(run);
  ASSERT_GT(w.points.size(), 600u);
  double worst = 0;
  for (const glm::dvec3& q : w.points) worst = std::max(worst, distanceToAnatomy(q));
  EXPECT_LT(worst, 0.6);
  EXPECT_GT(noseHits(w), 40u);
  fs::remove_all(dir);
}

TEST(PatientSpace, IndexSpaceIgnoresTheDirectionsAndAxesCodesSetThem) {
  // In index space the LPS-axes grid is drawn unturned: its nose (towards -y of the index axes)
  // faces the orbit's default camera, not the anterior one.
  RenderSettings s = small();
  s.patientSpace = false;
  const RenderRun run = renderGrid(anatomyGrid(frames()[1].directions), s);
  EXPECT_FALSE(run.patient.has_value());
  EXPECT_EQ(run.cameraSpec.view, ViewPreset::Orbit);
  // directionsFromCode: the letter each index axis points to.
  const glm::dmat3 lpi = directionsFromCode("LPI");
  EXPECT_EQ(lpi[0], glm::dvec3(-1, 0, 0));
  EXPECT_EQ(lpi[1], glm::dvec3(0, -1, 0));
  EXPECT_EQ(lpi[2], glm::dvec3(0, 0, -1));
  EXPECT_EQ(directionsFromCode("asr")[0], glm::dvec3(0, 1, 0));
  for (const char* bad : {"RA", "RAX", "RRS", "RLS", "RASI"}) EXPECT_THROW((void)directionsFromCode(bad), std::invalid_argument) << bad;
}

TEST(ViewPresets, EachLooksAlongItsAxisWithSuperiorOrAnteriorUp) {
  struct Want {
    ViewPreset view;
    glm::dvec3 forward, up;
  };
  const Want wants[] = {{ViewPreset::Anterior, {0, -1, 0}, {0, 0, 1}}, {ViewPreset::Posterior, {0, 1, 0}, {0, 0, 1}},
                        {ViewPreset::Left, {1, 0, 0}, {0, 0, 1}},      {ViewPreset::Right, {-1, 0, 0}, {0, 0, 1}},
                        {ViewPreset::Superior, {0, 0, -1}, {0, 1, 0}}, {ViewPreset::Inferior, {0, 0, 1}, {0, 1, 0}}};
  const glm::dmat3 turn = rotation(35, 25);
  for (const Want& w : wants) {
    SCOPED_TRACE(viewPresetName(w.view));
    CameraSpec spec;
    spec.view = w.view;
    spec = resolveView(spec, true);
    EXPECT_EQ(spec.azimuthDeg, 0.0);
    EXPECT_EQ(spec.elevationDeg, 0.0);
    const Camera c(spec, glm::dvec3(-1), glm::dvec3(1), 64, 64, turn);
    // The camera's vectors are in the scene's axes: turned back by the frame they are the view's.
    EXPECT_LT(glm::length(turn * c.forward() - w.forward), 1e-9);
    EXPECT_LT(glm::length(turn * c.up() - w.up), 1e-9);
  }
  // Anterior puts the patient's right on the image's left, as facing a person.
  CameraSpec a;
  a.view = ViewPreset::Anterior;
  const Camera c(resolveView(a, true), glm::dvec3(-1), glm::dvec3(1), 64, 64);
  EXPECT_LT(glm::length(c.right() - glm::dvec3(-1, 0, 0)), 1e-9);
  // Given angles orbit about the preset; Auto is the orbit without a patient space.
  a.azimuthDeg = 90;
  a.azimuthGiven = true;
  const Camera turned(resolveView(a, true), glm::dvec3(-1), glm::dvec3(1), 64, 64);
  EXPECT_LT(glm::length(turned.forward() - glm::dvec3(1, 0, 0)), 1e-9);  // anterior + 90 = the left view
  EXPECT_EQ(resolveView(CameraSpec{}, false).view, ViewPreset::Orbit);
  EXPECT_EQ(resolveView(CameraSpec{}, false).azimuthDeg, 30.0);
  EXPECT_EQ(resolveView(CameraSpec{}, true).view, ViewPreset::Anterior);
  for (const char* name : {"anterior", "posterior", "left", "right", "superior", "inferior", "orbit", "auto"})
    EXPECT_EQ(viewPresetName(*parseViewPreset(name)), std::string(name));
  EXPECT_FALSE(parseViewPreset("front").has_value());
}

// ---- framing -------------------------------------------------------------------------------------

bool raySphere(const Ray& r, const glm::dvec3& c, double radius) {
  const glm::dvec3 oc = r.origin - c;
  const double b = glm::dot(oc, r.dir), q = glm::dot(oc, oc) - radius * radius;
  const double disc = b * b - q;
  return disc >= 0 && (-b + std::sqrt(disc)) > 0;
}

TEST(Framing, ASphereFillingItsBoxIsNeverCroppedForAnyFovOrAspect) {
  const glm::dvec3 lo(-3, -2, 5), hi(5, 6, 13);  // a cube of side 8: its inscribed sphere has radius 4
  const glm::dvec3 centre = 0.5 * (lo + hi);
  for (double fov : {10.0, 30.0, 60.0, 90.0, 120.0})
    for (glm::ivec2 size : {glm::ivec2(60, 180), glm::ivec2(120, 120), glm::ivec2(180, 60), glm::ivec2(90, 60)})
      for (bool ortho : {false, true})
        for (double az : {0.0, 37.0, 90.0}) {
          CameraSpec spec;
          spec.fovDeg = fov;
          spec.ortho = ortho;
          spec.azimuthDeg = az;
          spec.fitDistance = true;
          const Camera c(spec, lo, hi, size.x, size.y);
          int border = 0;
          for (int x = 0; x < size.x; ++x)
            for (int y : {0, size.y - 1}) border += raySphere(c.ray(x, y), centre, 4.0);
          for (int y = 0; y < size.y; ++y)
            for (int x : {0, size.x - 1}) border += raySphere(c.ray(x, y), centre, 4.0);
          EXPECT_EQ(border, 0) << "fov " << fov << " size " << size.x << "x" << size.y << (ortho ? " ortho" : "");
          // Every box corner (on the bounding sphere) projects into the image.
          const glm::dmat4 m = c.projection() * c.view();
          for (int k = 0; k < 8; ++k) {
            const glm::dvec4 p = m * glm::dvec4(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z, 1.0);
            EXPECT_LE(std::abs(p.x / p.w), 1.0 + 1e-9);
            EXPECT_LE(std::abs(p.y / p.w), 1.0 + 1e-9);
          }
        }
}

TEST(Framing, AnExplicitDistanceKeepsItsMeaning) {
  CameraSpec spec;
  spec.distance = 3.0;
  const Camera c(spec, glm::dvec3(-1), glm::dvec3(1), 64, 64);
  EXPECT_NEAR(glm::length(c.eye()), 3.0 * std::sqrt(3.0), 1e-9);
  // The fitted distance at the default fov: 1 / sin(15 deg) bounding radii.
  EXPECT_NEAR(fittingDistance(spec, 64, 64), 1.0 / std::sin(15.0 * kPi / 180), 1e-12);
  EXPECT_NEAR(fittingDistance(spec, 128, 64), 1.0 / std::sin(15.0 * kPi / 180), 1e-12);
  EXPECT_GT(fittingDistance(spec, 64, 128), fittingDistance(spec, 64, 64));  // portrait: the width binds
}

TEST(Framing, ARenderedBoxFillingCubeHasNoHitOnTheBorder) {
  for (double fov : {10.0, 120.0})
    for (glm::ivec2 size : {glm::ivec2(48, 144), glm::ivec2(144, 48), glm::ivec2(96, 96)}) {
      RenderSettings s = small(size.x, size.y);
      s.iso.reset();
      s.camera.fovDeg = fov;
      Scene scene = loadScene("synthetic:cube,n=32,a=15.5", s.load, 0.0);
      const RenderRun run = renderScene(std::move(scene), s);
      ASSERT_GT(run.hitPixels, std::size_t(size.x * size.y / 20));
      int border = 0;
      for (int x = 0; x < size.x; ++x) border += run.hits.hit(x, 0) + run.hits.hit(x, size.y - 1);
      for (int y = 0; y < size.y; ++y) border += run.hits.hit(0, y) + run.hits.hit(size.x - 1, y);
      EXPECT_EQ(border, 0) << "fov " << fov << " size " << size.x << "x" << size.y;
    }
}

// ---- several surfaces ----------------------------------------------------------------------------

TEST(Surfaces, SkinAt35PercentOverTheSkullShowsBothAndOpaqueEqualsOneSurface) {
  const std::string input = "synthetic:phantom,n=64";
  RenderSettings s = small(128, 128);
  s.iso.reset();
  const glm::vec3 skin(1.0f, 0.2f, 0.1f), bone(0.1f, 0.3f, 1.0f);
  s.surfaces = {{-500.0, skin, 0.35}, {kPhantomBoneIso, bone, 1.0}};
  const RenderRun both = renderScene(loadScene(input, s.load, 0.0), s);
  ASSERT_EQ(both.surfaces.size(), 2u);
  // Each surface alone, in its colour, blended by hand where both hit.
  RenderSettings one = small(128, 128);
  one.iso = -500.0;
  one.shading.baseColour = skin;
  const RenderRun skinOnly = renderScene(loadScene(input, one.load, 0.0), one);
  one.iso = kPhantomBoneIso;
  one.shading.baseColour = bone;
  const RenderRun boneOnly = renderScene(loadScene(input, one.load, 0.0), one);
  EXPECT_EQ(both.surfaces[0].hitPixels, skinOnly.hitPixels);
  EXPECT_EQ(both.surfaces[1].hitPixels, boneOnly.hitPixels);
  const Camera& cam = *both.camera;
  std::size_t overlap = 0, mixed = 0;
  for (std::size_t i = 0; i < both.hits.position.size(); ++i) {
    const bool a = skinOnly.hits.position[i].w > 0.5f, b = boneOnly.hits.position[i].w > 0.5f;
    EXPECT_EQ(both.hits.position[i].w > 0.5f, a || b);
    if (!(a && b)) continue;
    const bool skinFront = cam.depth(glm::dvec3(skinOnly.hits.position[i])) < cam.depth(glm::dvec3(boneOnly.hits.position[i]));
    if (!skinFront) continue;
    ++overlap;
    for (int c = 0; c < 3; ++c) {
      const double want = 0.35 * skinOnly.rgba[4 * i + c] + 0.65 * boneOnly.rgba[4 * i + c];
      EXPECT_NEAR(double(both.rgba[4 * i + c]), want, 1.0);
    }
    // Between the two colours: the red of the skin and the blue of the bone both show.
    mixed += both.rgba[4 * i] > boneOnly.rgba[4 * i] && both.rgba[4 * i + 2] > skinOnly.rgba[4 * i + 2];
  }
  EXPECT_GT(overlap, 2000u);
  EXPECT_GT(mixed, overlap * 9 / 10);
  // One opaque --surface is the --iso image, byte for byte.
  RenderSettings single = small(128, 128);
  single.iso.reset();
  single.surfaces = {{kPhantomBoneIso, kBaseColour, 1.0}};
  const RenderRun layered = renderScene(loadScene(input, single.load, 0.0), single);
  RenderSettings plain = small(128, 128);
  plain.iso = kPhantomBoneIso;
  const RenderRun direct = renderScene(loadScene(input, plain.load, 0.0), plain);
  EXPECT_EQ(layered.rgba, direct.rgba);
}

TEST(Surfaces, CompositingIsFrontToBackByDepth) {
  // Two one-pixel layers at depths 2 and 1 (the second nearer): the nearer is blended first.
  CameraSpec spec;
  const Camera cam(spec, glm::dvec3(-1), glm::dvec3(1), 1, 1);
  HitImage far = HitImage::empty(1, 1), near = HitImage::empty(1, 1);
  far.position[0] = glm::vec4(glm::vec3(cam.eye() + 3.0 * cam.forward()), 1.0f);
  near.position[0] = glm::vec4(glm::vec3(cam.eye() + 2.0 * cam.forward()), 1.0f);
  const std::vector<std::uint8_t> red{200, 0, 0, 255}, blue{0, 0, 200, 255};
  const Composite c = compositeSurfaces({{&far, &red, 1.0}, {&near, &blue, 0.25}}, cam, glm::vec3(0.0f));
  EXPECT_EQ(c.rgba[0], 150);  // 0.75 of the red behind
  EXPECT_EQ(c.rgba[2], 50);   // 0.25 of the blue in front
  EXPECT_EQ(c.front.position[0], near.position[0]);
}

// ---- colour by value and by label ----------------------------------------------------------------

TEST(ColourMaps, TheKnotsAreThePublishedValues) {
  const auto near = [](glm::vec3 a, std::uint32_t hex) {
    const glm::vec3 b(float(hex >> 16 & 0xff) / 255.0f, float(hex >> 8 & 0xff) / 255.0f, float(hex & 0xff) / 255.0f);
    return glm::length(a - b) < 1e-6f;
  };
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Viridis, 0.0), 0x440154));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Viridis, 0.5), 0x21918c));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Viridis, 1.0), 0xfde725));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Magma, 0.0), 0x000004));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Magma, 1.0), 0xfcfdbf));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::CoolWarm, 0.0), 0x3b4cc0));
  EXPECT_TRUE(near(colourMapAt(ColourMapName::CoolWarm, 1.0), 0xb40426));
  EXPECT_NEAR(colourMapAt(ColourMapName::Gray, 0.25).g, 0.25f, 1e-6f);
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Viridis, 7.0), 0xfde725));  // clamped
  EXPECT_TRUE(near(colourMapAt(ColourMapName::Viridis, std::nan("")), 0x440154));
  // The diverging map is light at its middle and its ends are a blue and a red.
  const glm::vec3 mid = colourMapAt(ColourMapName::CoolWarm, 0.5);
  EXPECT_GT(std::min({mid.r, mid.g, mid.b}), 0.8f);
}

TEST(ColourByValue, ARampGivesTheMapsColoursWhereItsValuesAre) {
  const fs::path dir = fs::temp_directory_path() / "isopoint_colour_value";
  fs::create_directories(dir);
  // The surface: a ball of radius 12 about the origin; the colour: a second volume holding x.
  Grid ball = test::gridFrom(glm::ivec3(33), glm::dvec3(1.0), [](const glm::dvec3& p) { return 12.0 - glm::length(p - glm::dvec3(16)); });
  Grid ramp = test::gridFrom(glm::ivec3(33), glm::dvec3(1.0), [](const glm::dvec3& p) { return p.x; });
  const std::string rampPath = (dir / "ramp.nrrd").string();
  writeNrrdFile(ramp, rampPath, false);
  RenderSettings s = small(96, 96);
  s.shading.colourMap = ColourMap::Value;
  s.colour.volume = rampPath;
  s.colour.range = glm::dvec2(4.0, 28.0);
  const RenderRun run = renderGrid(ball, s);
  ASSERT_GT(run.hitPixels, 800u);
  ASSERT_TRUE(run.colourRange.has_value());
  // Expected base colours from the hit positions alone: the ramp's value there is x.
  std::vector<glm::vec3> want(run.hits.position.size(), kBaseColour);
  double xmin = 1e9, xmax = -1e9;
  std::size_t left = 0, right = 0;
  for (std::size_t i = 0; i < want.size(); ++i)
    if (run.hits.position[i].w > 0.5f) {
      const double x = run.hits.position[i].x;
      want[i] = colourMapAt(ColourMapName::Viridis, (x - 4.0) / 24.0);
      xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    }
  ShadingOptions o;
  o.colourMap = ColourMap::Value;
  const std::vector<std::uint8_t> shaded = shadeCpu(run.hits, *run.camera, o, &want);
  int worst = 0;
  for (std::size_t i = 0; i < shaded.size(); ++i) worst = std::max(worst, std::abs(int(shaded[i]) - int(run.rgba[i])));
  EXPECT_LE(worst, 1);
  // At the low end the map is violet (blue over green), at the high end yellow (green over blue).
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (run.hits.position[i].w < 0.5f) continue;
    const double x = run.hits.position[i].x;
    const std::uint8_t* p = &run.rgba[4 * i];
    if (x < xmin + 1.0) left += p[2] > p[1];
    if (x > xmax - 1.0) right += p[1] > p[2];
  }
  EXPECT_GT(left, 5u);
  EXPECT_GT(right, 5u);
  // Without a range, the 2nd to 98th percentiles of the values at the hits.
  s.colour.range.reset();
  const RenderRun autoRange = renderGrid(ball, s);
  ASSERT_TRUE(autoRange.colourRange.has_value());
  EXPECT_GT(autoRange.colourRange->x, xmin - 0.01);
  EXPECT_LT(autoRange.colourRange->y, xmax + 0.01);
  EXPECT_GT(autoRange.colourRange->y - autoRange.colourRange->x, 0.8 * (xmax - xmin));
  fs::remove_all(dir);
}

// Three balls labelled 1, 2, 3 along x.
Grid threeLabels() {
  return test::gridFrom(glm::ivec3(48, 20, 20), glm::dvec3(1.0), [](const glm::dvec3& p) {
    for (int k = 0; k < 3; ++k)
      if (glm::length(p - glm::dvec3(8 + 16 * k, 9.5, 9.5)) < 6.0) return double(k + 1);
    return 0.0;
  });
}

int nearestBall(const glm::dvec3& p) {
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(p.x - (8 + 16 * k)) < std::abs(p.x - (8 + 16 * best))) best = k;
  return best + 1;
}

TEST(ColourByLabel, ThreeLabelsGiveThreeColoursFromThePaletteOrTheTable) {
  const fs::path dir = fs::temp_directory_path() / "isopoint_colour_labels";
  fs::create_directories(dir);
  const std::string table = (dir / "labels.txt").string();
  std::ofstream(table) << "# index name R G B A\n0 background 0 0 0 0\n1 red 255 0 0 255\n2 green 0 255 0 255\n3 blue 0 0 255 255\n";
  for (bool withTable : {false, true}) {
    SCOPED_TRACE(withTable ? "table" : "default palette");
    RenderSettings s = small(144, 64);
    s.iso = 0.5;
    s.shading.colourMap = ColourMap::Labels;
    if (withTable) s.colour.labelTable = table;
    const RenderRun run = renderGrid(threeLabels(), s);
    ASSERT_GT(run.hitPixels, 300u);
    const LabelPalette palette = withTable ? loadColourTable(table) : LabelPalette();
    std::vector<glm::vec3> want(run.hits.position.size(), kBaseColour);
    std::set<int> seen;
    for (std::size_t i = 0; i < want.size(); ++i)
      if (run.hits.position[i].w > 0.5f) {
        const int label = nearestBall(glm::dvec3(run.hits.position[i]));
        want[i] = palette.colour(label);
        seen.insert(label);
      }
    EXPECT_EQ(seen, (std::set<int>{1, 2, 3}));
    ShadingOptions o;
    o.colourMap = ColourMap::Labels;
    const std::vector<std::uint8_t> shaded = shadeCpu(run.hits, *run.camera, o, &want);
    std::size_t off = 0;
    for (std::size_t i = 0; i < shaded.size(); ++i) off += std::abs(int(shaded[i]) - int(run.rgba[i])) > 1;
    EXPECT_EQ(off, 0u);
  }
  // The table's colours are its rows', not the default palette's.
  const LabelPalette fromTable = loadColourTable(table);
  EXPECT_EQ(fromTable.colour(1), glm::vec3(1, 0, 0));
  EXPECT_EQ(fromTable.colour(3), glm::vec3(0, 0, 1));
  EXPECT_NE(LabelPalette().colour(1), fromTable.colour(1));
  fs::remove_all(dir);
}

TEST(ColourByLabel, LabelAtTakesTheMostCommonNonZeroNeighbour) {
  Grid g = test::gridFrom(glm::ivec3(8, 4, 4), glm::dvec3(1.0), [](const glm::dvec3& p) { return p.x < 4.5 ? 0.0 : p.y < 1.5 ? 7.0 : 9.0; });
  EXPECT_EQ(labelAt(g, glm::dvec3(4.5, 0.5, 0.5)), 7);  // between background and 7
  EXPECT_EQ(labelAt(g, glm::dvec3(5.5, 1.2, 0.5)), 7);  // 7 7 9 9 in y: a tie goes to the first found
  EXPECT_EQ(labelAt(g, glm::dvec3(5.5, 2.5, 2.5)), 9);
  // In a cell of background voxels within a voxel of a label (a fitted surface just outside it),
  // the 4^3 block finds the label; two voxels away there is none.
  EXPECT_EQ(labelAt(g, glm::dvec3(3.6, 0.2, 0.2)), 7);
  EXPECT_EQ(labelAt(g, glm::dvec3(1.2, 0.2, 0.2)), 0);
  EXPECT_EQ(labelAt(g, glm::dvec3(-3, 0, 0)), 0);  // outside
}

TEST(ColourTable, MalformedTablesFailNamingTheLineAndTheReason) {
  const LabelPalette p = parseColourTable("# comment\n\n  4 Left-Lateral-Ventricle 120 18 134 0\n5 x 1 2 3\n", "t.txt");
  EXPECT_EQ(p.size(), 2u);
  EXPECT_NEAR(p.colour(4).r, 120.0f / 255.0f, 1e-6f);
  struct Bad {
    const char* text;
    const char* reason;
  };
  for (const Bad& b : {Bad{"1 a 1 2\n", "line 1: expected"}, Bad{"1 a 1 2 256\n", "line 1: colour component '256'"},
                       Bad{"1 a 1 2 3\n1 b 1 2 3\n", "line 2: label 1 is listed twice"}, Bad{"-1 a 1 2 3\n", "line 1: label '-1'"},
                       Bad{"1.5 a 1 2 3\n", "label '1.5'"}, Bad{"# nothing\n", "no colour rows"},
                       Bad{"1 a 1 2 3 999\n", "alpha '999'"}, Bad{"99999999999999999999 a 1 2 3\n", "label '99999999999999999999'"}}) {
    try {
      (void)parseColourTable(b.text, "t.txt");
      ADD_FAILURE() << "accepted: " << b.text;
    } catch (const VolumeError& e) {
      EXPECT_NE(std::string(e.what()).find("t.txt: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.reason), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((void)loadColourTable("/nonexistent/labels.txt"), VolumeError);
  EXPECT_THROW((void)loadColourTable(fs::temp_directory_path().string()), VolumeError);
}

// ---- overlays ------------------------------------------------------------------------------------

TEST(Overlays, TheColourBarRunsFromHighAtTheTopToLowAtTheBottom) {
  std::vector<std::uint8_t> rgba(std::size_t(200) * 160 * 4, 0);
  const Canvas canvas{rgba, 200, 160};
  drawColourBar(canvas, ColourMapName::Viridis, glm::dvec2(0, 1));
  const ColourBarBox b = colourBarBox(200, 160);
  const auto at = [&](int x, int y) { return glm::ivec3(rgba[(std::size_t(y) * 200 + x) * 4], rgba[(std::size_t(y) * 200 + x) * 4 + 1], rgba[(std::size_t(y) * 200 + x) * 4 + 2]); };
  EXPECT_EQ(at(b.x0, b.y0), glm::ivec3(0xfd, 0xe7, 0x25));
  EXPECT_EQ(at(b.x1 - 1, b.y1 - 1), glm::ivec3(0x44, 0x01, 0x54));
  // Its labels are drawn left of it: some light pixels there, none right of the bar.
  int label = 0, beyond = 0;
  for (int y = b.y0; y < b.y0 + 7; ++y) {
    for (int x = 0; x < b.x0; ++x) label += at(x, y).r > 200;
    for (int x = b.x1; x < 200; ++x) beyond += at(x, y).r > 0;
  }
  EXPECT_GT(label, 3);
  EXPECT_EQ(beyond, 0);
}

TEST(Overlays, TheOrientationMarkerPointsRightToTheImageLeftInTheAnteriorView) {
  CameraSpec spec;
  spec.view = ViewPreset::Anterior;
  const Camera c(resolveView(spec, true), glm::dvec3(-1), glm::dvec3(1), 256, 256);
  std::vector<std::uint8_t> rgba(std::size_t(256) * 256 * 4, 0);
  drawOrientationMarker(Canvas{rgba, 256, 256}, c, PatientFrame{});
  // Centroids of the red (R) and blue (S) strokes against the marker's centre.
  glm::dvec2 red(0), blue(0);
  int nr = 0, nb = 0;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      const std::uint8_t* p = &rgba[(std::size_t(y) * 256 + x) * 4];
      if (p[0] > 200 && p[2] < 100) red += glm::dvec2(x, y), ++nr;
      if (p[2] > 200 && p[0] < 100) blue += glm::dvec2(x, y), ++nb;
    }
  ASSERT_GT(nr, 10);
  ASSERT_GT(nb, 10);
  red /= nr;
  blue /= nb;
  EXPECT_LT(red.x, blue.x - 5);  // R to the image's left of the marker's centre (where S stands out)
  EXPECT_LT(blue.y, 256 - 40);   // S points up, away from the bottom corner
}

}  // namespace
}  // namespace isopoint
