// The `.slim` file: a hand-made 3-level model of every degree comes back bit for bit; the bytes are
// the layout share/slim_format.md gives; every corruption is refused with the file's name and the
// reason (never a crash); a failed write leaves no file.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "volumes/load.h"
#include "volumes/slim_file.h"

using namespace isopoint;

namespace {

namespace fs = std::filesystem;

/// A folder of its own per test, removed afterwards.
class SlimFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("isopoint_slim_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_ / "locked", fs::perms::owner_all, ec);
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string file(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return path(name);
  }
  fs::path dir_;
};

/// A right-handed orthonormal frame turned by the angles a (about z) and b (about x).
void setFrame(Surfel& s, double a, double b) {
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  s.u = {ca, sa, 0};
  s.v = {-sa * cb, ca * cb, sb};
  s.n = glm::cross(s.u, s.v);
}

/// Root 0 (level 0) with children 1, 2 (level 1); 1 has leaves 3, 4 and 2 has leaf 5 (level 2).
/// The numbers are awkward on purpose: -0, a subnormal, 1/3, huge and tiny magnitudes.
SlimModel makeModel(int degree) {
  SlimModel m;
  m.degree = degree;
  m.tErr = 0.0123456789012345678;
  m.alpha = 2.0 / 3.0;
  m.root = 0;
  const int parents[] = {-1, 0, 0, 1, 1, 2};
  const int levels[] = {0, 1, 1, 2, 2, 2};
  const int firsts[] = {1, 3, 5, -1, -1, -1};
  const int counts[] = {2, 2, 1, 0, 0, 0};
  for (int i = 0; i < 6; ++i) {
    Surfel s;
    s.centre = {1.0 / 3.0 + i, -1234.5678e10 * i, i == 0 ? -0.0 : 1e-300 * i};
    setFrame(s, 0.3 * i + 0.1, -0.7 * i);
    s.radius = 40.0 / (1 << i) + 1.0 / 7.0;
    for (int k = 0; k < slimCoefficientCount(degree); ++k)
      s.coefficients[std::size_t(k)] = k == 0 ? 4.9406564584124654e-324 : (k % 2 ? -1.0 : 1.0) / (3.0 + k + i);
    s.level = levels[i];
    s.parent = parents[i];
    s.firstChild = firsts[i];
    s.childCount = counts[i];
    s.leaf = counts[i] == 0;
    s.cover = i == 1;  // one internal surfel a level-of-detail cover, the other not
    m.surfels.push_back(s);
  }
  return m;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool sameBits(const glm::dvec3& a, const glm::dvec3& b) { return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z); }

void expectSameModel(const SlimModel& a, const SlimModel& b) {
  EXPECT_EQ(a.degree, b.degree);
  EXPECT_TRUE(sameBits(a.tErr, b.tErr));
  EXPECT_TRUE(sameBits(a.alpha, b.alpha));
  EXPECT_EQ(a.root, b.root);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Surfel &s = a.surfels[i], &t = b.surfels[i];
    SCOPED_TRACE("surfel " + std::to_string(i));
    EXPECT_TRUE(sameBits(s.centre, t.centre));
    EXPECT_TRUE(sameBits(s.u, t.u) && sameBits(s.v, t.v) && sameBits(s.n, t.n));
    EXPECT_TRUE(sameBits(s.radius, t.radius));
    for (int k = 0; k < kSlimMaxCoefficients; ++k) EXPECT_TRUE(sameBits(s.coefficients[std::size_t(k)], t.coefficients[std::size_t(k)])) << k;
    EXPECT_EQ(s.level, t.level);
    EXPECT_EQ(s.parent, t.parent);
    EXPECT_EQ(s.firstChild, t.firstChild);
    EXPECT_EQ(s.childCount, t.childCount);
    EXPECT_EQ(s.leaf, t.leaf);
    EXPECT_EQ(s.cover, t.cover);
  }
}

// --- editing bytes as share/slim_format.md lays them out ---------------------------------------

void patchU32(std::string& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + std::size_t(i)] = char((v >> (8 * i)) & 0xff);
}
void patchU64(std::string& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + std::size_t(i)] = char((v >> (8 * i)) & 0xff);
}
void patchF64(std::string& b, std::size_t at, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  patchU64(b, at, bits);
}
std::uint32_t readU32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(std::uint8_t(b[at + std::size_t(i)])) << (8 * i);
  return v;
}
std::uint64_t readU64(const std::string& b, std::size_t at) {
  return std::uint64_t(readU32(b, at)) | std::uint64_t(readU32(b, at + 4)) << 32;
}
/// Rewrites the CRC-32 at the end, so the edit is what the reader must catch.
void reseal(std::string& b) {
  const std::size_t body = b.size() - 4;
  patchU32(b, body, std::uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(b.data()), uInt(body))));
}

/// Offset of surfel `i`'s field at `field` bytes into its record (degree 2: 6 coefficients).
std::size_t at(std::size_t i, std::size_t field, int degree = 2) { return 48 + i * slimRecordBytes(degree) + field; }
// Record fields of a degree-2 model (coefficients take 48 bytes from 104).
constexpr std::size_t kU = 24, kN = 72, kRadius = 96, kLevel = 152, kParent = 156, kFirstChild = 160, kChildCount = 164,
                      kLeaf = 168, kReserved = 172;

const std::uint64_t kBudget = std::uint64_t(256) << 20;

/// Expects `bytes` refused by the parser with a message naming "bad.slim" and holding `reason`.
void expectRefused(const std::string& bytes, const std::string& reason, std::uint64_t maxMemory = kBudget) {
  try {
    (void)parseSlim(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), "bad.slim", maxMemory);
    ADD_FAILURE() << "accepted; expected a refusal with '" << reason << "'";
  } catch (const VolumeError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("bad.slim: ", 0), 0u) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << "'" << what << "' lacks '" << reason << "'";
  }
}

/// `bytes` with one edit (and, when `sealed`, a checksum that agrees with it).
template <class Edit>
std::string edited(const Edit& edit, bool sealed = true) {
  std::string b = encodeSlim(makeModel(2));
  edit(b);
  if (sealed) reseal(b);
  return b;
}

// --- round trips ---------------------------------------------------------------------------------

TEST_F(SlimFileTest, RoundTripsEveryDegreeBitForBit) {
  for (int degree : {1, 2, 3}) {
    SCOPED_TRACE("degree " + std::to_string(degree));
    const SlimModel m = makeModel(degree);
    const std::string p = path("model" + std::to_string(degree) + ".slim");
    writeSlim(m, p);
    EXPECT_EQ(fs::file_size(p), 48 + 6 * slimRecordBytes(degree) + 4);
    const SlimModel back = loadSlim(p, kBudget);
    expectSameModel(m, back);
    // the format is canonical: what was read encodes to the very bytes of the file
    std::ifstream in(p, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(encodeSlim(back), bytes);
  }
}

TEST_F(SlimFileTest, ReadsVersionOneFilesWithoutCovers) {
  SlimModel m = makeModel(2);
  for (Surfel& s : m.surfels) s.cover = false;
  std::string b = encodeSlim(m);
  patchU32(b, 8, 1);
  reseal(b);
  expectSameModel(m, loadSlim(file("v1.slim", b), kBudget));
  EXPECT_EQ(inspectSlim(path("v1.slim"), kBudget).version, 1u);
}

TEST_F(SlimFileTest, RoundTripsAFlatModel) {
  SlimModel m;
  m.degree = 1;
  m.tErr = 0.5;
  for (int i = 0; i < 3; ++i) {
    Surfel s;
    s.centre = glm::dvec3(i);
    s.radius = 1.0 + i;
    s.coefficients = {0.25 * i, -0.5, 0.125};
    s.level = 1;
    m.surfels.push_back(s);
  }
  writeSlim(m, path("flat.slim"));
  expectSameModel(m, loadSlim(path("flat.slim"), kBudget));
}

TEST_F(SlimFileTest, BytesAreTheDocumentedLittleEndianLayout) {
  const SlimModel m = makeModel(3);
  const std::string b = encodeSlim(m);
  ASSERT_EQ(b.size(), 48u + 6 * 208 + 4);
  EXPECT_EQ(b.substr(0, 8), std::string("ISOSLIM\0", 8));
  EXPECT_EQ(b.substr(8, 4), std::string("\x02\0\0\0", 4));  // version 2
  EXPECT_EQ(readU32(b, 12), 48u);                           // header size
  EXPECT_EQ(readU32(b, 16), 3u);                            // degree
  EXPECT_EQ(readU32(b, 20), 0u);                            // root
  EXPECT_EQ(readU64(b, 24), 6u);                            // surfel count
  std::uint64_t bits = 0;
  std::memcpy(&bits, &m.tErr, 8);
  EXPECT_EQ(readU64(b, 32), bits);
  std::memcpy(&bits, &m.alpha, 8);
  EXPECT_EQ(readU64(b, 40), bits);
  // surfel 3: centre.x at 0, n.z at 88, radius at 96, the 10 coefficients from 104, then the ints
  const Surfel& s = m.surfels[3];
  std::memcpy(&bits, &s.centre.x, 8);
  EXPECT_EQ(readU64(b, at(3, 0, 3)), bits);
  std::memcpy(&bits, &s.n.z, 8);
  EXPECT_EQ(readU64(b, at(3, 88, 3)), bits);
  std::memcpy(&bits, &s.radius, 8);
  EXPECT_EQ(readU64(b, at(3, 96, 3)), bits);
  std::memcpy(&bits, &s.coefficients[9], 8);
  EXPECT_EQ(readU64(b, at(3, 104 + 72, 3)), bits);
  EXPECT_EQ(readU32(b, at(3, 184, 3)), 2u);           // level
  EXPECT_EQ(readU32(b, at(3, 188, 3)), 1u);           // parent
  EXPECT_EQ(readU32(b, at(3, 192, 3)), 0xffffffffu);  // first child -1
  EXPECT_EQ(readU32(b, at(3, 196, 3)), 0u);           // child count
  EXPECT_EQ(readU32(b, at(3, 200, 3)), 1u);           // leaf
  EXPECT_EQ(readU32(b, at(3, 204, 3)), 0u);           // flags: a leaf is no cover
  EXPECT_EQ(readU32(b, at(1, 204, 3)), 1u);           // surfel 1 is a cover
  EXPECT_EQ(readU32(b, at(2, 204, 3)), 0u);
  EXPECT_EQ(readU32(b, b.size() - 4), std::uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(b.data()), uInt(b.size() - 4))));
}

TEST_F(SlimFileTest, InspectSumsTheModelUp) {
  writeSlim(makeModel(3), path("m.slim"));
  const SlimFileInfo info = inspectSlim(path("m.slim"), kBudget);
  EXPECT_EQ(info.version, 2u);
  EXPECT_EQ(info.degree, 3);
  EXPECT_EQ(info.surfels, 6u);
  EXPECT_EQ(info.leaves, 3u);
  EXPECT_EQ(info.levels, 3);
  EXPECT_EQ(info.root, 0);
  EXPECT_TRUE(sameBits(info.tErr, makeModel(3).tErr));
}

TEST_F(SlimFileTest, RecognisesSlimInputsByExtensionOrMagic) {
  EXPECT_TRUE(isSlimInput("missing/Model.SLIM"));
  writeSlim(makeModel(1), path("model.slim"));
  fs::copy_file(path("model.slim"), path("model.bin"));
  EXPECT_TRUE(isSlimInput(path("model.bin")));
  EXPECT_FALSE(isSlimInput(file("points.ply", "ply\nformat ascii 1.0\n")));
  EXPECT_FALSE(isSlimInput(file("short.bin", "ISOSLIM")));
  EXPECT_FALSE(isSlimInput(dir_.string()));
  EXPECT_FALSE(isSlimInput(path("none.bin")));
}

// --- refusals ------------------------------------------------------------------------------------

TEST_F(SlimFileTest, EveryTruncationIsRefusedNamingTheFile) {
  const std::string whole = encodeSlim(makeModel(1));
  for (std::size_t size = 0; size < whole.size(); ++size) {
    SCOPED_TRACE("size " + std::to_string(size));
    const std::string p = file("cut.slim", whole.substr(0, size));
    try {
      (void)loadSlim(p, kBudget);
      ADD_FAILURE() << "accepted";
    } catch (const VolumeError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(p + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(size == 0 ? "empty" : "truncated"), std::string::npos) << what;
    }
  }
}

TEST_F(SlimFileTest, RefusesABadHeader) {
  expectRefused(edited([](std::string& b) { b[0] = 'X'; }), "magic");
  expectRefused(std::string("ISOSLAM", 7), "magic");
  expectRefused(edited([](std::string& b) { patchU32(b, 8, 3); }), "unsupported .slim version 3 (this build reads versions 1 and 2)");
  expectRefused(edited([](std::string& b) { patchU32(b, 12, 64); }), "header size 64");
  expectRefused(edited([](std::string& b) { patchU32(b, 16, 4); }), "degree 4 is not 1, 2 or 3");
  expectRefused(edited([](std::string& b) { patchU32(b, 16, 0); }), "degree 0 is not 1, 2 or 3");
  expectRefused(edited([](std::string& b) { patchU64(b, 24, 0); }), "no surfels");
  expectRefused(edited([](std::string& b) { patchF64(b, 32, std::nan("")); }), "T_err nan");
  expectRefused(edited([](std::string& b) { patchF64(b, 40, 0.0); }), "alpha 0 is not a positive");
  expectRefused(edited([](std::string& b) { patchU32(b, 20, 6); }), "root index 6");
  expectRefused(edited([](std::string& b) { patchU32(b, 20, 1); }), "surfel 0: no parent, but the model's root is surfel 1");
}

TEST_F(SlimFileTest, RefusesACountThatDisagreesWithTheBytes) {
  expectRefused(edited([](std::string& b) { patchU64(b, 24, 7); }), "truncated or a lying count: 7 surfels");
  expectRefused(edited([](std::string& b) { patchU64(b, 24, std::uint64_t(1) << 40); }), "more than 32-bit indices");
  expectRefused(edited([](std::string& b) { patchU64(b, 24, 0x7fffffff); }), "truncated or a lying count");
  expectRefused(edited([](std::string& b) { patchU64(b, 24, 5); }), "176 trailing bytes");
  expectRefused(edited([](std::string& b) { b += "garbage"; }, false), "7 trailing bytes after the checksum");
}

TEST_F(SlimFileTest, RefusesAHugeCountAgainstTheBudgetBeforeReading) {
  // A sparse file exactly as large as its count says: only the budget can refuse it, and it must
  // do so from the header (reading 1 GiB would take the memory the budget protects).
  std::string header = encodeSlim(makeModel(3)).substr(0, 48);
  const std::uint64_t count = 5'000'000;
  patchU64(header, 24, count);
  const std::string p = file("huge.slim", header);
  ASSERT_EQ(::truncate(p.c_str(), off_t(48 + count * 208 + 4)), 0);
  try {
    (void)loadSlim(p, kBudget);
    ADD_FAILURE() << "accepted";
  } catch (const VolumeError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(p + ": needs ", 0), 0u) << what;
    EXPECT_NE(what.find("5000000 surfels"), std::string::npos) << what;
    EXPECT_NE(what.find("more than the memory budget of 256.0 MiB (--max-memory)"), std::string::npos) << what;
  }
  // the same refusal from the parser, for a file that fits its bytes but not a small budget
  expectRefused(encodeSlim(makeModel(2)), "more than the memory budget of 1000 bytes", 1000);
}

TEST_F(SlimFileTest, RefusesABadChecksum) {
  expectRefused(edited([](std::string& b) { b[at(2, 110)] ^= 0x10; }, false), "checksum mismatch");
  expectRefused(edited([](std::string& b) { b[b.size() - 1] ^= 0x01; }, false), "checksum mismatch");
  expectRefused(edited([](std::string& b) { b[33] ^= 0x40; }, false), "checksum mismatch");  // tErr too
}

TEST_F(SlimFileTest, RefusesBadNumbers) {
  expectRefused(edited([](std::string& b) { patchF64(b, at(3, kRadius), std::nan("")); }), "surfel 3: radius nan is not a positive finite number");
  expectRefused(edited([](std::string& b) { patchF64(b, at(3, kRadius), 0.0); }), "surfel 3: radius 0 is not");
  expectRefused(edited([](std::string& b) { patchF64(b, at(3, kRadius), -1.0); }), "surfel 3: radius -1 is not");
  expectRefused(edited([](std::string& b) { patchF64(b, at(1, 8), std::numeric_limits<double>::infinity()); }), "surfel 1: its centre is not finite");
  expectRefused(edited([](std::string& b) { patchF64(b, at(4, 104 + 40), -std::numeric_limits<double>::infinity()); }), "surfel 4: coefficient 5 is not finite");
  expectRefused(edited([](std::string& b) { patchF64(b, at(0, kN + 16), std::nan("")); }), "surfel 0: its frame is not finite");
}

TEST_F(SlimFileTest, RefusesAFrameThatIsNotOrthonormal) {
  const Surfel s = makeModel(2).surfels[2];
  expectRefused(edited([&](std::string& b) { patchF64(b, at(2, kU), s.u.x * (1 + 1e-5)); }), "surfel 2: its frame (u, v, n) is not orthonormal");
  expectRefused(edited([&](std::string& b) {
                  const glm::dvec3 u = s.u + 1e-5 * s.v;  // tilted towards v, renormalised: still not orthogonal
                  const glm::dvec3 w = u / glm::length(u);
                  patchF64(b, at(2, kU), w.x), patchF64(b, at(2, kU + 8), w.y), patchF64(b, at(2, kU + 16), w.z);
                }),
                "not orthonormal: two axes have dot product");
  expectRefused(edited([&](std::string& b) {
                  patchF64(b, at(2, kN), -s.n.x), patchF64(b, at(2, kN + 8), -s.n.y), patchF64(b, at(2, kN + 16), -s.n.z);
                }),
                "surfel 2: its frame (u, v, n) is left-handed");
  // within the tolerance the frame is taken as it is (and comes back bit for bit)
  const std::string close = edited([&](std::string& b) { patchF64(b, at(2, kU), s.u.x * (1 + 1e-8)); });
  const SlimModel m = parseSlim(reinterpret_cast<const std::uint8_t*>(close.data()), close.size(), "close.slim", kBudget);
  EXPECT_TRUE(sameBits(m.surfels[2].u.x, s.u.x * (1 + 1e-8)));
}

TEST_F(SlimFileTest, RefusesInconsistentLinks) {
  expectRefused(edited([](std::string& b) { patchU32(b, at(2, kChildCount), 3); }), "surfel 2: children 5..7 are out of range");
  expectRefused(edited([](std::string& b) { patchU32(b, at(2, kFirstChild), 99); }), "surfel 2: children 99..99 are out of range");
  expectRefused(edited([](std::string& b) { patchU32(b, at(2, kFirstChild), 0xffffff00); }), "are out of range");
  expectRefused(edited([](std::string& b) { patchU32(b, at(4, kParent), 99); }), "surfel 4: parent index 99 is out of range");
  expectRefused(edited([](std::string& b) { patchU32(b, at(4, kParent), 0xfffffffe); }), "surfel 4: parent index -2 is out of range");
  // 1 and 3 name each other as parents: the first one met names a later surfel
  expectRefused(edited([](std::string& b) { patchU32(b, at(1, kParent), 3); }), "surfel 1: parent 3 is not before it (a cycle");
  expectRefused(edited([](std::string& b) { patchU32(b, at(4, kParent), 2); }), "surfel 1: child 4 names parent 2, not this surfel");
  expectRefused(edited([](std::string& b) { patchU32(b, at(5, kParent), 1); }), "surfel 2: child 5 names parent 1");
  expectRefused(edited([](std::string& b) {
                  patchU32(b, at(2, kFirstChild), 0xffffffff), patchU32(b, at(2, kChildCount), 0), patchU32(b, at(2, kLeaf), 1);
                }),
                "surfel 5: not among the children of its parent 2");
  expectRefused(edited([](std::string& b) { patchU32(b, at(5, kLevel), 3); }), "surfel 5: level 3 under parent 2 of level 1");
  expectRefused(edited([](std::string& b) { patchU32(b, at(0, kLevel), 0xffffffff); }), "surfel 0: level -1 is negative");
  expectRefused(edited([](std::string& b) { patchU32(b, at(5, kLevel), 1); }), "surfel 5: level 1 after level 2");
  expectRefused(edited([](std::string& b) { patchU32(b, at(3, kChildCount), 0xffffffff); }), "surfel 3: child count -1 is negative");
  expectRefused(edited([](std::string& b) { patchU32(b, at(3, kFirstChild), 4); }), "surfel 3: no children but first child 4");
  expectRefused(edited([](std::string& b) { patchU32(b, at(0, kLeaf), 1); }), "surfel 0: it is marked a leaf but has 2 children");
  expectRefused(edited([](std::string& b) { patchU32(b, at(0, kLeaf), 2); }), "surfel 0: leaf flag 2 is not 0 or 1");
  expectRefused(edited([](std::string& b) { patchU32(b, at(5, kReserved), 7); }), "surfel 5: flags 7 has bits other than the cover flag");
  expectRefused(edited([](std::string& b) { patchU32(b, at(5, kReserved), 1); }), "surfel 5: it is marked both a leaf and a cover");
  // Version 1 files: the same layout, its flags word reserved (0), no covers.
  expectRefused(edited([](std::string& b) { patchU32(b, 8, 1); }), "surfel 1: reserved field 1 is not 0");
  expectRefused(edited([](std::string& b) { patchU32(b, at(3, kParent), 0xffffffff); }), "surfel 3: no parent, but the model's root is surfel 0");
}

TEST_F(SlimFileTest, RefusalsFromAFileNameIt) {
  const std::string p = file("nan.slim", edited([](std::string& b) { patchF64(b, at(3, kRadius), std::nan("")); }));
  try {
    (void)loadSlim(p, kBudget);
    ADD_FAILURE() << "accepted";
  } catch (const VolumeError& e) {
    EXPECT_EQ(std::string(e.what()), p + ": surfel 3: radius nan is not a positive finite number");
  }
  EXPECT_THROW((void)loadSlim(dir_.string(), kBudget), VolumeError);
  EXPECT_THROW((void)loadSlim(path("none.slim"), kBudget), VolumeError);
  EXPECT_THROW((void)inspectSlim(file("x.slim", "ISOSLIM"), kBudget), VolumeError);
}

// --- writing -------------------------------------------------------------------------------------

TEST_F(SlimFileTest, AFailedWriteLeavesNoFile) {
  // a folder that is a file: no process can write beneath it, root included
  const std::string notAFolder = file("plain", "x");
  EXPECT_THROW(writeSlim(makeModel(2), notAFolder + "/model.slim"), std::runtime_error);
  EXPECT_FALSE(fs::exists(notAFolder + "/model.slim"));

  // a model the reader would refuse is not written, and the file it would replace stays whole
  const std::string p = path("keep.slim");
  writeSlim(makeModel(1), p);
  SlimModel bad = makeModel(2);
  bad.surfels[3].radius = std::nan("");
  EXPECT_THROW(writeSlim(bad, p), std::invalid_argument);
  bad = makeModel(2);
  bad.surfels[3].coefficients[9] = 1.0;  // a degree-2 file has no room for it
  EXPECT_THROW(writeSlim(bad, p), std::invalid_argument);
  expectSameModel(loadSlim(p, kBudget), makeModel(1));
  EXPECT_THROW(writeSlim(SlimModel{}, path("empty.slim")), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path("empty.slim")));
  // and no temporary is left behind: the folder holds "plain" and "keep.slim"
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(SlimFileTest, AWriteToAFolderWithoutWritePermissionLeavesNoFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes through folder permissions";
  const fs::path locked = dir_ / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_THROW(writeSlim(makeModel(2), (locked / "model.slim").string()), std::runtime_error);
  EXPECT_FALSE(fs::exists(locked / "model.slim"));
  EXPECT_TRUE(fs::is_empty(locked));
}

}  // namespace
