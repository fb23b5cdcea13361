#include "fixtures.h"

#include <gdcmAttribute.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#include <gdcmMediaStorage.h>
#include <gdcmUIDGenerator.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace isopoint::test {

namespace fs = std::filesystem;

TempFolder::TempFolder(const std::string& tag) {
  path_ = fs::temp_directory_path() / ("isopoint_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempFolder::~TempFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string TempFolder::file(const std::string& name, const std::string& bytes) const {
  const std::string p = path(name);
  fs::create_directories(fs::path(p).parent_path());
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  return p;
}

std::size_t TempFolder::entries() const {
  return std::size_t(std::distance(fs::directory_iterator(path_), fs::directory_iterator()));
}

void writeMetaImageFixture(const Grid& g, const std::string& path) {
  const glm::dvec3 lps(-1, -1, 1);
  auto v3 = [](const glm::dvec3& v) {
    char b[128];
    std::snprintf(b, sizeof b, "%.17g %.17g %.17g", v.x, v.y, v.z);
    return std::string(b);
  };
  std::string h = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n";
  h += "TransformMatrix = " + v3(lps * g.directions[0]) + " " + v3(lps * g.directions[1]) + " " + v3(lps * g.directions[2]) + "\n";
  h += "Offset = " + v3(lps * g.origin) + "\nElementSpacing = " + v3(g.spacing) + "\n";
  h += "DimSize = " + std::to_string(g.dims.x) + " " + std::to_string(g.dims.y) + " " + std::to_string(g.dims.z) + "\n";
  h += "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
  for (float v : g.values) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    for (int s = 24; s >= 0; s -= 8) h += char((bits >> s) & 0xff);
  }
  std::ofstream(path, std::ios::binary) << h;
}

void writeDicomSeriesFixture(const Grid& g, const std::string& folder, double intercept) {
  gdcm::Trace::WarningOff();  // GDCM prints to stderr by default; the reader reports its own errors
  gdcm::Trace::ErrorOff();
  fs::create_directories(folder);
  gdcm::UIDGenerator uids;
  const std::string series = uids.Generate(), study = uids.Generate(), frame = uids.Generate();
  const glm::dvec3 lps(-1, -1, 1);
  const glm::dvec3 row = lps * g.directions[0], column = lps * g.directions[1];
  for (int k = 0; k < g.dims.z; ++k) {
    gdcm::ImageWriter w;
    gdcm::Image& im = w.GetImage();
    im.SetNumberOfDimensions(2);
    im.SetDimension(0, unsigned(g.dims.x));
    im.SetDimension(1, unsigned(g.dims.y));
    im.SetPixelFormat(gdcm::PixelFormat::UINT16);
    im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    const glm::dvec3 p = lps * (g.origin + g.directions[2] * (k * g.spacing.z));
    for (unsigned a = 0; a < 3; ++a) im.SetOrigin(a, p[int(a)]);  // SetOrigin(double*) copies only NumberOfDimensions (2)
    const double cosines[6] = {row.x, row.y, row.z, column.x, column.y, column.z};
    im.SetDirectionCosines(cosines);
    im.SetSpacing(0, g.spacing.x);
    im.SetSpacing(1, g.spacing.y);
    im.SetSpacing(2, g.spacing.z);
    im.SetIntercept(intercept);
    im.SetSlope(1.0);
    std::vector<std::uint16_t> pixels(std::size_t(g.dims.x) * std::size_t(g.dims.y));
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        const double stored = g.at(i, j, k) - intercept;
        if (stored < 0 || stored > 65535 || stored != std::floor(stored)) throw std::invalid_argument("fixture value not storable");
        pixels[std::size_t(j) * std::size_t(g.dims.x) + std::size_t(i)] = std::uint16_t(stored);
      }
    gdcm::DataElement data(gdcm::Tag(0x7fe0, 0x0010));
    data.SetByteValue(reinterpret_cast<const char*>(pixels.data()), std::uint32_t(pixels.size() * 2));
    im.SetDataElement(data);
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::MediaStorage ms(gdcm::MediaStorage::CTImageStorage);
    gdcm::DataElement sop(gdcm::Tag(0x0008, 0x0016));
    sop.SetByteValue(ms.GetString(), std::uint32_t(std::strlen(ms.GetString())));
    sop.SetVR(gdcm::VR::UI);
    ds.Replace(sop);
    auto put = [&](std::uint16_t gr, std::uint16_t el, const std::string& value, gdcm::VR vr) {
      gdcm::DataElement de{gdcm::Tag(gr, el)};
      std::string v = value;
      if (v.size() % 2) v += vr == gdcm::VR::UI ? '\0' : ' ';
      de.SetByteValue(v.data(), std::uint32_t(v.size()));
      de.SetVR(vr);
      ds.Replace(de);
    };
    put(0x0008, 0x0018, uids.Generate(), gdcm::VR::UI);
    put(0x0008, 0x0060, "CT", gdcm::VR::CS);
    put(0x0020, 0x000d, study, gdcm::VR::UI);
    put(0x0020, 0x000e, series, gdcm::VR::UI);
    put(0x0020, 0x0052, frame, gdcm::VR::UI);
    put(0x0020, 0x0013, std::to_string(k + 1), gdcm::VR::IS);
    // names run backwards against the slice order
    char name[32];
    std::snprintf(name, sizeof name, "IM%04d.dcm", g.dims.z - k);
    w.SetFileName((fs::path(folder) / name).string().c_str());
    if (!w.Write()) throw std::runtime_error("GDCM could not write the DICOM fixture");
  }
}

void writeVdbFixture(const std::string& path, const std::string& type) {
  openvdb::initialize();
  openvdb::GridPtrVec grids;
  const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(5, 4, 3));
  auto fill = [&](auto grid, auto value) {
    grid->tree().fill(box, value, true);
    grid->setName(type);
    grids.push_back(grid);
  };
  if (type == "double") fill(openvdb::DoubleGrid::create(0.0), 2.5);
  else if (type == "int32") fill(openvdb::Int32Grid::create(0), 7);
  else if (type == "vec3s") fill(openvdb::Vec3SGrid::create(), openvdb::Vec3s(1, 2, 3));
  else if (type == "half") {  // a float grid saved at half precision (OpenVDB's saveFloatAsHalf)
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setSaveFloatAsHalf(true);
    fill(g, 0.375f);
  } else if (type == "fog") {
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    fill(g, 0.5f);
  } else if (type == "levelset") {
    auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(4.0f, openvdb::Vec3f(0), 0.5f);
    g->setName(type);
    grids.push_back(g);
  } else if (type == "empty") {
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName(type);
    grids.push_back(g);
  } else {
    throw std::invalid_argument("unknown VDB fixture " + type);
  }
  for (auto& g : grids) g->addStatsMetadata();
  openvdb::io::File(path).write(grids);
}

CliResult runIsopoint(const std::string& args) {
  const std::string cmd = std::string(ISOPOINT_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TimedRun runIsopointTimed(const std::vector<std::string>& args, double deadline) {
  std::vector<std::string> argv{ISOPOINT_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  int out[2];
  if (pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    dup2(out[1], 2);
    execv(cargv[0], cargv.data());
    _exit(127);
  }
  close(out[1]);
  TimedRun run;
  char buf[4096];
  for (;;) {
    const double left = deadline - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (left <= 0) {
      kill(pid, SIGKILL);
      run.timedOut = true;
      break;
    }
    pollfd p{out[0], POLLIN, 0};
    if (poll(&p, 1, int(std::ceil(left * 1000))) <= 0) continue;
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    run.output.append(buf, std::size_t(n));
  }
  close(out[0]);
  int status = 0;
  rusage ru{};
  while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.peakKiB = ru.ru_maxrss;
  if (WIFEXITED(status)) run.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) run.signal = WTERMSIG(status);
  return run;
}

}  // namespace isopoint::test
