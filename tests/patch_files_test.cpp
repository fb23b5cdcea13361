// The patch readers and `synthetic-patches:`: the shared teapot in BPT and Newell's format is
// Newell's data control point for control point; the BPT sphere lies on the unit sphere with its
// normals out; RIB transforms place patches where RenderMan would (worked out by hand here); split
// patches keep the surface; hostile and unreadable files are refused with the file and the reason.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <sstream>

#include "core/patches.h"
#include "test_support.h"
#include "volumes/load.h"
#include "volumes/patch_files.h"

using namespace isopoint;
using namespace isopoint::test;

namespace {

namespace fs = std::filesystem;

/// A folder of its own per test, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : dir_(fs::temp_directory_path() / ("isopoint_patches_" + tag + "_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string file(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return path(name);
  }

 private:
  fs::path dir_;
};

PatchSet parseText(const std::string& format, const std::string& text, PatchFileInfo* info = nullptr, std::uint64_t maxMemory = 0) {
  return parsePatches(format, reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), "inline." + format, maxMemory, info);
}

/// `call` throws a VolumeError whose message starts with "`name`: " and holds `reason`.
void expectRefusal(const std::function<void()>& call, const std::string& name, const std::string& reason) {
  try {
    call();
    ADD_FAILURE() << "no error; expected " << name << ": ..." << reason;
  } catch (const VolumeError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(name + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(reason), std::string::npos) << message << "\n  expected: " << reason;
  }
}

void expectBytesRefused(const std::string& format, const std::string& text, const std::string& reason, std::uint64_t maxMemory = 0) {
  expectRefusal([&] { (void)parseText(format, text, nullptr, maxMemory); }, "inline." + format, reason);
}

void expectFileRefused(const std::string& path, const std::string& reason, std::uint64_t maxMemory = 0) {
  expectRefusal([&] { (void)loadPatches(path, maxMemory); }, path, reason);
}

void expectSameSets(const PatchSet& got, const PatchSet& want) {
  ASSERT_EQ(got.patches.size(), want.patches.size());
  for (std::size_t p = 0; p < want.patches.size(); ++p) {
    ASSERT_EQ(got.patches[p].degreeU, want.patches[p].degreeU) << "patch " << p;
    ASSERT_EQ(got.patches[p].degreeV, want.patches[p].degreeV) << "patch " << p;
    ASSERT_EQ(got.patches[p].control.size(), want.patches[p].control.size()) << "patch " << p;
    for (std::size_t k = 0; k < want.patches[p].control.size(); ++k)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(got.patches[p].control[k][c], want.patches[p].control[k][c]) << "patch " << p << " point " << k << " axis " << c;
  }
}

void expectNear(const glm::dvec3& got, const glm::dvec3& want, double tolerance, const std::string& what = "") {
  EXPECT_NEAR(got.x, want.x, tolerance) << what;
  EXPECT_NEAR(got.y, want.y, tolerance) << what;
  EXPECT_NEAR(got.z, want.z, tolerance) << what;
}

bool anyNoteHas(const PatchFileInfo& info, const std::string& text) {
  for (const std::string& note : info.notes)
    if (note.find(text) != std::string::npos) return true;
  return false;
}

long peakRssKiB() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

std::string patchFile(const std::string& name) {
  const std::string data = dataDir();
  return data.empty() ? "" : data + "/bezier/" + name;
}

/// `Patch "bilinear"` over the four points, u fastest (P00 P10 P01 P11).
std::string bilinear(const std::vector<glm::dvec3>& p) {
  std::ostringstream s;
  s.precision(17);
  s << "Patch \"bilinear\" \"P\" [";
  for (const glm::dvec3& q : p) s << ' ' << q.x << ' ' << q.y << ' ' << q.z;
  s << " ]\n";
  return s.str();
}

const std::vector<glm::dvec3> kSquare = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};

}  // namespace

// --- the shared files ---------------------------------------------------------------------------

TEST(SharedPatchFiles, TeapotInBptAndNewellIsUtahTeapot) {
  if (dataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  PatchFileInfo bptInfo, newellInfo;
  const PatchSet bpt = loadPatches(patchFile("bpt/teapot.bpt"), 0, &bptInfo);
  const std::string newellPath = patchFile("newell/teapot");
  EXPECT_TRUE(isPatchInput(newellPath));
  const PatchSet newell = loadPatches(newellPath, 0, &newellInfo);
  // utahTeapot() comes oriented; so do both readers' sets.
  expectSameSets(bpt, utahTeapot());
  expectSameSets(newell, utahTeapot());
  EXPECT_EQ(bptInfo.format, "BPT");
  EXPECT_EQ(newellInfo.format, "Newell");
  for (const PatchFileInfo* info : {&bptInfo, &newellInfo}) {
    EXPECT_EQ(info->patches, 32u);
    EXPECT_EQ(info->controlPoints, 512u);
    EXPECT_EQ(info->maxDegreeU, 3);
    EXPECT_EQ(info->maxDegreeV, 3);
    EXPECT_TRUE(info->turnedOutward);  // Newell's point order faces in (core/teapot.cpp)
  }
  // MANIFEST.md: 302 of the 306 vertices are referenced.
  EXPECT_TRUE(anyNoteHas(newellInfo, "4 vertices unreferenced")) << ::testing::PrintToString(newellInfo.notes);
}

TEST(SharedPatchFiles, BptPointsAreReadInTheFileOrder) {
  if (dataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  // The first patch as the file writes it, read independently; the reader's copy, turned back
  // when orientOutward turned the set, holds them at control[k] in the same order.
  const std::string path = patchFile("bpt/teapot.bpt");
  std::ifstream in(path);
  int count = 0, du = 0, dv = 0;
  in >> count >> du >> dv;
  std::vector<glm::dvec3> raw(16);
  for (glm::dvec3& p : raw) in >> p.x >> p.y >> p.z;
  ASSERT_TRUE(in.good());
  PatchFileInfo info;
  PatchSet set = loadPatches(path, 0, &info);
  BezierPatch first = set.patches[0];
  if (info.turnedOutward) flipPatch(first);
  for (std::size_t k = 0; k < 16; ++k) EXPECT_EQ(first.control[k], raw[k]) << "point " << k;
}

TEST(SharedPatchFiles, CountsMatchTheManifest) {
  if (dataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  for (const auto& [file, count] : std::vector<std::pair<std::string, std::size_t>>{
           {"teapot.bpt", 32}, {"teacup.bpt", 26}, {"teaspoon.bpt", 16}, {"sphere.bpt", 8}}) {
    SCOPED_TRACE(file);
    PatchFileInfo info;
    const PatchSet set = loadPatches(patchFile("bpt/" + file), 0, &info);
    EXPECT_EQ(set.patches.size(), count);
    EXPECT_EQ(info.patches, count);
    EXPECT_EQ(info.controlPoints, 16 * count);
    EXPECT_TRUE(info.notes.empty()) << ::testing::PrintToString(info.notes);
    EXPECT_NO_THROW(validatePatchSet(set));
  }
}

TEST(SharedPatchFiles, SphereLiesOnTheUnitSphereWithItsNormalsOut) {
  if (dataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const PatchSet set = loadPatches(patchFile("bpt/sphere.bpt"), 0);
  constexpr int kSteps = 8;
  for (std::size_t p = 0; p < set.patches.size(); ++p)
    for (int a = 0; a <= kSteps; ++a)
      for (int b = 0; b <= kSteps; ++b) {
        const double u = double(a) / kSteps, v = double(b) / kSteps;
        const glm::dvec3 f = evaluatePatch(set.patches[p], u, v);
        EXPECT_NEAR(glm::length(f), 1.0, 1e-2) << "patch " << p << " at " << u << ", " << v;
        EXPECT_GT(glm::dot(patchNormal(set.patches[p], u, v), f), 0.0) << "patch " << p << " at " << u << ", " << v;
      }
}

// --- RIB ----------------------------------------------------------------------------------------

TEST(RibPatches, ATranslatedBilinearSquareLandsWhereExpected) {
  PatchFileInfo info;
  const PatchSet set = parseText("rib", "Translate 1 2 3\n" + bilinear(kSquare), &info);
  ASSERT_EQ(set.patches.size(), 1u);
  const BezierPatch& p = set.patches[0];
  EXPECT_EQ(p.degreeU, 1);
  EXPECT_EQ(p.degreeV, 1);
  // A flat patch encloses nothing: orientOutward leaves it, and P's u-fastest order shows.
  EXPECT_FALSE(info.turnedOutward);
  EXPECT_EQ(p.at(0, 0), glm::dvec3(1, 2, 3));
  EXPECT_EQ(p.at(1, 0), glm::dvec3(2, 2, 3));
  EXPECT_EQ(p.at(0, 1), glm::dvec3(1, 3, 3));
  EXPECT_EQ(p.at(1, 1), glm::dvec3(2, 3, 3));
  EXPECT_EQ(info.format, "RIB");
  EXPECT_EQ(info.patches, 1u);
  EXPECT_EQ(info.controlPoints, 4u);
}

TEST(RibPatches, BicubicPointsRunWithUFastest) {
  std::ostringstream rib;
  rib << "Basis \"bezier\" 3 \"bezier\" 3\nPatch \"bicubic\" \"P\" [";
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) rib << ' ' << i << ' ' << 10 * j << " 0";
  rib << "]\n";
  const PatchSet set = parseText("rib", rib.str());
  ASSERT_EQ(set.patches.size(), 1u);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(set.patches[0].at(i, j), glm::dvec3(i, 10 * j, 0)) << i << ", " << j;
}

TEST(RibPatches, RotateNinetyAboutZTakesXToY) {
  const PatchSet set = parseText("rib", "Rotate 90 0 0 1\n" + bilinear({{1, 0, 0}, {2, 0, 0}, {1, 1, 0}, {2, 1, 0}}));
  const BezierPatch& p = set.patches[0];
  expectNear(p.at(0, 0), {0, 1, 0}, 1e-15);
  expectNear(p.at(1, 0), {0, 2, 0}, 1e-15);
  expectNear(p.at(0, 1), {-1, 1, 0}, 1e-15);
  expectNear(p.at(1, 1), {-1, 2, 0}, 1e-15);
  // An axis that is not unit, and an angle of another quarter.
  const PatchSet back = parseText("rib", "Rotate -90 0 0 7\n" + bilinear({{0, 1, 0}, {0, 2, 0}, {-1, 1, 0}, {-1, 2, 0}}));
  expectNear(back.patches[0].at(1, 1), {2, 1, 0}, 1e-15);
  // A third of a turn about the diagonal takes x to y, y to z. The tilted square's enclosed volume
  // is rounding only, so its corners are compared whatever orientOutward made of their order.
  const PatchSet third = parseText("rib", "Rotate 120 1 1 1\n" + bilinear(kSquare));
  for (const glm::dvec3& want : {glm::dvec3(0, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1), glm::dvec3(0, 1, 1)})
    EXPECT_TRUE(std::any_of(third.patches[0].control.begin(), third.patches[0].control.end(),
                            [&](const glm::dvec3& c) { return glm::length(c - want) < 1e-15; }))
        << want.x << " " << want.y << " " << want.z;
}

TEST(RibPatches, TransformsPostMultiplyAsRenderManDoes) {
  // Scale acts on the points first, then Translate: (2x + 1, 2y, 2z), not 2 (x + 1).
  expectNear(parseText("rib", "Translate 1 0 0\nScale 2 2 2\n" + bilinear(kSquare)).patches[0].at(1, 1), {3, 2, 0}, 0);
  // ConcatTransform's 16 numbers are row-major for row vectors: the translation is the last row.
  expectNear(parseText("rib", "ConcatTransform [1 0 0 0 0 1 0 0 0 0 1 0 4 5 6 1]\n" + bilinear(kSquare)).patches[0].at(0, 0), {4, 5, 6}, 0);
  expectNear(parseText("rib", "Translate 1 0 0 ConcatTransform [2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1]\n" + bilinear(kSquare)).patches[0].at(1, 0),
             {3, 0, 0}, 0);
  // Transform replaces what was there, Identity resets it.
  expectNear(parseText("rib", "Translate 9 9 9\nTransform [1 0 0 0 0 1 0 0 0 0 1 0 0 0 7 1]\n" + bilinear(kSquare)).patches[0].at(0, 0),
             {0, 0, 7}, 0);
  expectNear(parseText("rib", "Translate 9 9 9 Identity\n" + bilinear(kSquare)).patches[0].at(0, 0), {0, 0, 0}, 0);
  // What comes before WorldBegin is the camera's transform: the model is in world space.
  expectNear(parseText("rib", "Translate 0 0 10\nWorldBegin\n" + bilinear(kSquare) + "WorldEnd\n").patches[0].at(0, 0), {0, 0, 0}, 0);
}

TEST(RibPatches, TransformBeginAndEndRestore) {
  const std::string rib = "Translate 0 0 1\n"
                          "TransformBegin\n  Translate 5 0 0\n" + bilinear(kSquare) + "TransformEnd\n" + bilinear(kSquare) +
                          "AttributeBegin\n  Scale 3 3 3\n  TransformBegin Translate 0 1 0 TransformEnd\n" + bilinear(kSquare) +
                          "AttributeEnd\n" + bilinear(kSquare);
  const PatchSet set = parseText("rib", rib);
  ASSERT_EQ(set.patches.size(), 4u);
  expectNear(set.patches[0].at(0, 0), {5, 0, 1}, 0);
  expectNear(set.patches[1].at(0, 0), {0, 0, 1}, 0);
  expectNear(set.patches[2].at(1, 1), {3, 3, 1}, 0);
  expectNear(set.patches[3].at(1, 1), {1, 1, 1}, 0);
}

TEST(RibPatches, AMirroredPatchIsTurnedSoItsNormalStaysOutward) {
  // The cube [-1, 1]^3 of six bilinear faces, each written with dF/du x dF/dv outward, except
  // that the +x face is the -x face (normal -x) under Scale -1 1 1. The mirror maps the -x face's
  // points to x = +1 and leaves its tangents (0, 0, 2) and (0, 2, 0) as they were, so without the
  // turn its normal would stay -x: inward. Turned, it is +x, and the cube is outward all round.
  const std::vector<glm::dvec3> minusX = {{-1, -1, -1}, {-1, -1, 1}, {-1, 1, -1}, {-1, 1, 1}};
  const std::string rib = bilinear(minusX) + "TransformBegin\nScale -1 1 1\n" + bilinear(minusX) + "TransformEnd\n" +
                          bilinear({{-1, 1, -1}, {-1, 1, 1}, {1, 1, -1}, {1, 1, 1}}) +        // +y
                          bilinear({{-1, -1, -1}, {1, -1, -1}, {-1, -1, 1}, {1, -1, 1}}) +    // -y
                          bilinear({{-1, -1, 1}, {1, -1, 1}, {-1, 1, 1}, {1, 1, 1}}) +        // +z
                          bilinear({{-1, -1, -1}, {-1, 1, -1}, {1, -1, -1}, {1, 1, -1}});     // -z
  PatchFileInfo info;
  const PatchSet set = parseText("rib", rib, &info);
  ASSERT_EQ(set.patches.size(), 6u);
  EXPECT_FALSE(info.turnedOutward);
  EXPECT_NEAR(signedVolume(set), 8.0, 1e-9);
  const BezierPatch& mirrored = set.patches[1];
  for (const glm::dvec3& c : mirrored.control) EXPECT_EQ(c.x, 1.0);
  expectNear(patchNormal(mirrored, 0.5, 0.5), {1, 0, 0}, 1e-12, "the mirrored face");
  expectNear(patchNormal(mirrored, 0.1, 0.8), {1, 0, 0}, 1e-12, "the mirrored face");
  for (std::size_t p = 0; p < set.patches.size(); ++p) {
    const glm::dvec3 f = evaluatePatch(set.patches[p], 0.3, 0.6);
    EXPECT_GT(glm::dot(patchNormal(set.patches[p], 0.3, 0.6), f), 0.0) << "face " << p;
  }
}

TEST(RibPatches, SkippedStatementsAreCountedInOneNote) {
  const std::string rib = "##RenderMan RIB\nversion 3.04\nDisplay \"teapot.tif\" \"file\" \"rgba\"\n"
                          "Format 640 480 1  # width height aspect\nProjection \"perspective\" \"fov\" [30]\n"
                          "FrameBegin 1\nWorldBegin\nColor [1 0 0]\nSurface \"plastic\" \"Ks\" [0.5]\nColor [0 1 0]\n"
                          "Basis \"bezier\" [3] \"bezier\" [3]\n" +
                          bilinear(kSquare) + "WorldEnd\nFrameEnd\n";
  PatchFileInfo info;
  (void)parseText("rib", rib, &info);
  ASSERT_EQ(info.notes.size(), 1u) << ::testing::PrintToString(info.notes);
  EXPECT_EQ(info.notes[0], "9 RIB statements skipped: version, Display, Format, Projection, FrameBegin, Color (2), Surface, FrameEnd");
}

TEST(RibPatches, TheBezierBasisMayBeWrittenAsItsMatrix) {
  const std::string bezier = "[-1 3 -3 1 3 -6 3 0 -3 3 0 0 1 0 0 0]";
  EXPECT_NO_THROW((void)parseText("rib", "Basis " + bezier + " 3 " + bezier + " 3\n" + bilinear(kSquare)));
}

TEST(RibPatches, UnreadableRibIsRefusedNamingTheStatementAndLine) {
  const std::string square = bilinear(kSquare);
  std::string p47 = "Patch \"bicubic\" \"P\" [";
  for (int k = 0; k < 47; ++k) p47 += " 0";
  p47 += "]\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"Basis \"b-spline\" 1 \"b-spline\" 1\n" + square, "line 1: Basis: unknown RIB basis 'b-spline'"},
      {"Basis \"bezier\" 3 \"catmull-rom\" 1\n" + square, "unknown RIB basis 'catmull-rom'"},
      {"Basis [-0.5 1.5 -1.5 0.5 1 -2.5 2 -0.5 -0.5 0 0.5 0 0 1 0 0] 1 \"bezier\" 3\n" + square,
       "unknown RIB basis (a matrix other than the Bezier basis)"},
      {square + "PatchMesh \"bicubic\" 4 \"nonperiodic\" 4 \"nonperiodic\" \"P\" [0 0 0]\n", "line 2: PatchMesh is not read"},
      {"Sphere 1 -1 1 360\n", "line 1: Sphere is not read"},
      {square + "\nPointsPolygons [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0]\n", "line 3: PointsPolygons is not read"},
      {p47, "line 1: Patch \"bicubic\" \"P\" has 47 values, not 48 (16 points x y z)"},
      {"Patch \"bilinear\" \"P\" [0 0 0 1 0 0 0 1 0 1 1 0 5]\n", "has 13 values, not 12"},
      {"Patch \"bilinear\" \"Pw\" [0 0 0 1 1 0 0 1 0 1 0 1 1 1 0 1]\n", "line 1: Patch with \"Pw\" is not read"},
      {"Patch \"bilinear\" \"Pz\" [0 1 2 3]\n", "Patch with \"Pz\" is not read"},
      {"Patch \"biquadratic\" \"P\" [0 0 0]\n", "Patch of type 'biquadratic' is not read"},
      {"Patch \"bilinear\" \"Cs\" [1 0 0 1 0 0 1 0 0 1 0 0]\n", "Patch \"bilinear\" has no \"P\""},
      {"Patch \"bilinear\" \"P\"\n", "a parameter without a value"},
      {square + "TransformEnd\n", "line 2: TransformEnd without a TransformBegin"},
      {"TransformBegin\n" + square + "AttributeEnd\n", "line 3: AttributeEnd closes the TransformBegin of line 1"},
      {"Translate 1 2\n" + square, "line 1: Translate takes 3 numbers: x y z, not 2 arguments"},
      {"Rotate 30 0 0 0\n" + square, "line 1: Rotate about an axis of no direction"},
      {"ConcatTransform [1 0 0 0 1 0]\n" + square, "ConcatTransform takes one array of 16 numbers, not of 6"},
      {"ConcatTransform [nan 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1]\n" + square, "line 2: Patch: patch 1 has a control point that is not finite"},
      {"Color [1 0 0\n" + square, "'Patch' inside the array of line 1"},
      {"Color [1 0 0]]\n", "line 1: ']' without '['"},
      {"Display \"x.tif\n", "line 1: a string that never ends"},
      {"Color [1 [0] 0]\n", "an array inside an array"},
      {"Color 1.2.3\n", "line 1: '1.2.3' is not a number"},
      {std::string("Patch \x81\x02", 8), "binary RIB is not read"},
      {"3 Patch\n", "line 1: expected a RIB request, found '3'"},
      {"WorldBegin\nColor [1 0 0]\nWorldEnd\n", "holds no Patch"},
      {"", "holds no Patch"},
  };
  for (const auto& [rib, reason] : cases) {
    SCOPED_TRACE(rib);
    expectBytesRefused("rib", rib, reason);
  }
}

// --- BPT and Newell -----------------------------------------------------------------------------

namespace {

/// A BPT file of one degree du x dv patch at the points (k, 2k, 3k), k the point's place in the file.
std::string bptPatch(int du, int dv) {
  std::string s = std::to_string(du) + " " + std::to_string(dv) + "\n";
  for (int k = 0; k < (du + 1) * (dv + 1); ++k) s += std::to_string(k) + " " + std::to_string(2 * k) + " " + std::to_string(3 * k) + "\n";
  return s;
}

std::string newellFile(const std::string& indices, const std::string& vertices) { return indices + vertices; }

/// One Newell patch over 16 collinear-free vertices: indices 1..16.
const std::string kNewellIndices = "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n";

std::string newellVertices(int count) {
  std::string s = std::to_string(count) + "\n";
  for (int k = 0; k < count; ++k) s += std::to_string(k % 4) + "," + std::to_string(k / 4) + "," + std::to_string((k % 4) * (k / 4)) + "\n";
  return s;
}

}  // namespace

TEST(BptPatches, PointsFillControlRowByRowInU) {
  // Degree 2 x 1: the file's point k is control[k] = control(i = k / 2, j = k % 2).
  PatchFileInfo info;
  const PatchSet set = parseText("bpt", "1\n" + bptPatch(2, 1), &info);
  const BezierPatch& p = set.patches[0];
  EXPECT_FALSE(info.turnedOutward);
  ASSERT_EQ(p.degreeU, 2);
  ASSERT_EQ(p.degreeV, 1);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(p.at(k / 2, k % 2), glm::dvec3(k, 2 * k, 3 * k)) << "point " << k;
}

TEST(BptPatches, HostileFilesAreRefusedWithTheReason) {
  TempDir dir("bpt");
  const std::string one = "1\n" + bptPatch(3, 3), two = "2\n" + bptPatch(3, 3) + bptPatch(1, 1);
  std::string lying = "1000000\n" + bptPatch(1, 1);
  lying.resize(60, ' ');
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"empty.bpt", "", "empty: no patch count"},
      {"zero.bpt", "0\n", "holds no patches"},
      {"word.bpt", "many\n", "line 1: the patch count 'many' is not a whole number"},
      {"lying.bpt", lying, "truncated or a lying count: 1000000 patches need at least 28000000 bytes, the file has 53 after the count"},
      {"overflow.bpt", "18446744073709551615\n" + bptPatch(1, 1), "need at least 2^64 bytes"},
      {"truncated.bpt", two.substr(0, two.size() - 3), "truncated: the file ends in patch 2 of 2 (expected the z of control point 4 of 4)"},
      {"no_degrees.bpt", "2\n" + bptPatch(1, 1) + std::string(40, ' '), "truncated: the file ends in patch 2 of 2 (expected its u degree)"},
      {"degree0.bpt", "1\n0 3\n" + std::string(100, '1'), "line 2: patch 1 has u degree '0' (1..15 allowed)"},
      {"degree99.bpt", "1\n3 99\n" + std::string(100, '1'), "line 2: patch 1 has v degree '99' (1..15 allowed)"},
      {"degree_neg.bpt", "1\n-1 3\n" + std::string(100, '1'), "patch 1 has u degree '-1'"},
      {"nan.bpt", "1\n1 1\n0 0 0\n1 0 0\nnan 1 0\n1 1 0\n", "line 5: patch 1 has a control point that is not finite (3 of 4)"},
      {"inf.bpt", "1\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 -inf\n", "patch 1 has a control point that is not finite (4 of 4)"},
      {"huge.bpt", "1\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 1e999\n", "line 6: patch 1, control point 4 of 4: '1e999' is not a number"},
      {"word2.bpt", "1\n1 1\n0 0 0\n1 zero 0\n0 1 0\n1 1 1\n", "line 4: patch 1, control point 2 of 4: 'zero' is not a number"},
      {"trailing.bpt", one + "7 8 9\n", "line 19: '7' follows the last of the 1 patch (trailing data)"},
  };
  for (const auto& [file, bytes, reason] : cases) {
    SCOPED_TRACE(file);
    expectFileRefused(dir.file(file, bytes), reason);
    expectBytesRefused("bpt", bytes, reason);
  }
}

TEST(BptPatches, ALyingCountIsRefusedQuicklyAllocatingNothing) {
  TempDir dir("bpt_rss");
  std::string lying = "1000000\n" + bptPatch(1, 1);
  lying.resize(60, '\n');
  const std::string path = dir.file("lying.bpt", lying);
  const long before = peakRssKiB();
  const auto start = std::chrono::steady_clock::now();
  expectFileRefused(path, "lying count", std::uint64_t(1) << 62);  // only the bytes check stands in the way
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
  EXPECT_LT(peakRssKiB() - before, 16 * 1024) << "peak RSS grew by more than 16 MiB";
}

TEST(BptPatches, TheBudgetIsCheckedBeforeThePatchesAreRead) {
  std::string many = "1000\n";
  for (int k = 0; k < 1000; ++k) many += bptPatch(3, 3);
  // The count alone, at the least a patch can take (128 bytes: no more than 64 KiB for 1000),
  // is past a budget of the text and 64 KiB.
  expectBytesRefused("bpt", many, "(1000 patches at 128 bytes or more each", many.size() + 64 * 1024);
  // Past that check, the bicubic patches (416 bytes each) as they arrive.
  expectBytesRefused("bpt", many, "(patch ", many.size() + 200 * 1024);
  EXPECT_EQ(parseText("bpt", many, nullptr, 4 << 20).patches.size(), 1000u);
  TempDir dir("bpt_budget");
  expectFileRefused(dir.file("many.bpt", many), "file is more than the memory budget of 1.0 KiB", 1024);
}

TEST(NewellPatches, ReadsTheIndexedFormat) {
  TempDir dir("newell");
  const std::string path = dir.file("tiny", newellFile(kNewellIndices, newellVertices(18)));
  EXPECT_TRUE(isPatchInput(path));
  PatchFileInfo info;
  const PatchSet set = loadPatches(path, 0, &info);
  ASSERT_EQ(set.patches.size(), 1u);
  EXPECT_EQ(info.format, "Newell");
  EXPECT_TRUE(anyNoteHas(info, "2 vertices unreferenced"));
  BezierPatch p = set.patches[0];
  if (info.turnedOutward) flipPatch(p);
  for (int k = 0; k < 16; ++k) EXPECT_EQ(p.control[std::size_t(k)], glm::dvec3(k % 4, k / 4, (k % 4) * (k / 4))) << "index " << k + 1;
  // Spaces around the commas and blank lines between the sections are fine.
  EXPECT_NO_THROW((void)parseText("newell", "1\n\n1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16\n\n" + newellVertices(16)));
}

TEST(NewellPatches, HostileFilesAreRefusedWithTheReason) {
  const std::string vertices = newellVertices(16);
  std::string nanVertices = vertices;
  nanVertices.replace(nanVertices.find("\n2,0,0\n") + 1, 1, "nan");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1\n0,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n" + vertices, "line 2: patch 1: index 1 is 0, outside 1..16"},
      {"1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,17\n" + vertices, "line 2: patch 1: index 16 is 17, outside 1..16"},
      {"1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15\n" + vertices, "line 2: patch 1 has 15 comma-separated indices, not 16 (the format holds bicubic patches only)"},
      {"1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,x\n" + vertices, "line 2: patch 1: index 16 'x' is not a whole number"},
      {kNewellIndices + nanVertices, "line 2: patch 1 has a control point that is not finite (vertex 3, line 6)"},
      {kNewellIndices + vertices + "1,2,3\n", "line 20: '1,2,3' follows the last of the 16 vertices (trailing data)"},
      {kNewellIndices + vertices.substr(0, vertices.size() - 6) + std::string(20, '\n'), "truncated: the file ends after 15 of 16 vertices"},
      {kNewellIndices, "truncated: no vertex count after the 1 patch"},
      {kNewellIndices + "1000000\n0,0,0\n", "truncated or a lying count: 1000000 vertices need at least 6000000 bytes"},
      {"5000000\n" + kNewellIndices.substr(2) + vertices, "truncated or a lying count: 5000000 patches need at least 160000000 bytes"},
      {kNewellIndices + "16\n0,0\n" + std::string(100, '\n'), "line 4: vertex 1 has 2 comma-separated values, not x,y,z"},
      {"0\n16\n", "holds no patches"},
      {"", "empty: no patch count"},
  };
  TempDir dir("newell_hostile");
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto& [bytes, reason] = cases[k];
    SCOPED_TRACE(bytes.substr(0, 60));
    expectBytesRefused("newell", bytes, reason);
    const std::string path = dir.file("case" + std::to_string(k), bytes);
    if (isPatchInput(path)) expectFileRefused(path, reason);  // those that still look like Newell's format
  }
}

// --- inputs and files ---------------------------------------------------------------------------

TEST(PatchInputs, AreRecognisedByExtensionSpecOrNewellContent) {
  TempDir dir("inputs");
  EXPECT_TRUE(isPatchInput("model.BPT"));
  EXPECT_TRUE(isPatchInput("scene.Rib"));
  EXPECT_TRUE(isPatchInput("synthetic-patches:teapot"));
  EXPECT_FALSE(isPatchInput("cloud.ply"));
  EXPECT_FALSE(isPatchInput(dir.path("missing")));
  EXPECT_FALSE(isPatchInput(dir.file("notes", "32\nhello\n")));
  EXPECT_FALSE(isPatchInput(dir.file("fifteen", "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15\n")));
  EXPECT_TRUE(isPatchInput(dir.file("newell", kNewellIndices + newellVertices(16))));
  expectFileRefused(dir.path("notes"), "not a patch file");
  expectFileRefused(dir.path("missing.bpt"), "no such file");
  const std::string folder = dir.path("folder.bpt");
  fs::create_directories(folder);
  expectFileRefused(folder, "a directory");
}

TEST(PatchInputs, OnlyRegularFilesAreOpenedAndNothingBlocks) {
  TempDir dir("special");
  const std::string fifo = dir.path("pipe.bpt"), bareFifo = dir.path("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(bareFifo.c_str(), 0600), 0);
  // Each call runs aside so that a reader that blocks fails the test instead of hanging it.
  const auto promptly = [](auto call) {
    auto pending = std::async(std::launch::async, call);
    ASSERT_EQ(pending.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "still blocked after 10 s";
    pending.get();
  };
  promptly([&] { expectFileRefused(fifo, "a FIFO"); });
  promptly([&] { EXPECT_FALSE(isPatchInput(bareFifo)); });
  promptly([&] { expectFileRefused("/dev/zero", "a character device"); });
  promptly([&] { EXPECT_FALSE(isPatchInput("/dev/zero")); });
}

TEST(PatchInputs, RibFilesAreReadFromDisk) {
  TempDir dir("rib_file");
  PatchFileInfo info;
  const PatchSet set = loadPatches(dir.file("square.rib", "Translate 0 0 2\n" + bilinear(kSquare)), 0, &info);
  ASSERT_EQ(set.patches.size(), 1u);
  EXPECT_EQ(set.patches[0].at(1, 1), glm::dvec3(1, 1, 2));
  const std::string bad = dir.file("bad.rib", bilinear(kSquare) + "NuPatch 4 4 [0 0 0 0 1 1 1 1] 0 1\n");
  expectFileRefused(bad, "line 2: NuPatch is not read");
}

TEST(PatchInputs, UnknownParserFormatIsRefused) { expectBytesRefused("obj", "v 1 2 3\n", "unknown patch format 'obj' (expected bpt, newell or rib)"); }

// --- synthetic-patches --------------------------------------------------------------------------

TEST(SyntheticPatches, TeapotIsUtahTeapot) {
  PatchFileInfo info;
  expectSameSets(loadPatches("synthetic-patches:teapot", 0, &info), utahTeapot());
  EXPECT_EQ(info.format, "synthetic-patches");
  EXPECT_EQ(info.patches, 32u);
  EXPECT_FALSE(info.turnedOutward);  // it comes outward already
}

TEST(SyntheticPatches, SplitKeepsTheSurfaceAndItsOrientation) {
  const PatchSet teapot = utahTeapot();
  for (int k : {2, 3}) {
    SCOPED_TRACE("split=" + std::to_string(k));
    PatchFileInfo info;
    const PatchSet split = loadPatches("synthetic-patches:teapot,split=" + std::to_string(k), 0, &info);
    ASSERT_EQ(split.patches.size(), teapot.patches.size() * std::size_t(k * k));
    EXPECT_EQ(info.patches, split.patches.size());
    EXPECT_FALSE(info.turnedOutward);
    for (std::size_t p = 0; p < teapot.patches.size(); ++p)
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
          const BezierPatch& sub = split.patches[(p * std::size_t(k) + std::size_t(a)) * std::size_t(k) + std::size_t(b)];
          for (int s = 0; s <= 4; ++s)
            for (int t = 0; t <= 4; ++t) {
              const double u = (a + s / 4.0) / k, v = (b + t / 4.0) / k;
              const std::string where = "patch " + std::to_string(p) + " sub " + std::to_string(a) + "," + std::to_string(b);
              expectNear(evaluatePatch(sub, s / 4.0, t / 4.0), evaluatePatch(teapot.patches[p], u, v), 1e-12, where);
              if (s == 2 && t == 2) expectNear(patchNormal(sub, 0.5, 0.5), patchNormal(teapot.patches[p], u, v), 1e-9, where);
            }
        }
  }
}

TEST(SyntheticPatches, BadSpecsAreRefusedListingWhatIsValid) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"synthetic-patches:cube", "unknown synthetic-patches shape 'cube' (expected teapot)"},
      {"synthetic-patches:", "missing shape name (expected teapot)"},
      {"synthetic-patches:teapot,n=4", "unknown key 'n' for synthetic-patches:teapot (expected split)"},
      {"synthetic-patches:teapot,split=0", "split must be a whole number in [1, 64]"},
      {"synthetic-patches:teapot,split=65", "split must be a whole number in [1, 64]"},
      {"synthetic-patches:teapot,split=1.5", "split must be a whole number in [1, 64]"},
      {"synthetic-patches:teapot,split=x", "not a number"},
  };
  for (const auto& c : cases) expectRefusal([&] { (void)loadPatches(c.first, 0); }, c.first, c.second);
  expectRefusal([&] { (void)loadPatches("synthetic-patches:teapot,split=64", 1 << 20); }, "synthetic-patches:teapot,split=64",
                "(131072 patches, besides the 0 bytes held while reading), more than the memory budget of 1.0 MiB");
}
