// Nothing a file or a command line says can hang isopoint or make it answer vaguely: special files
// in every place a header can name one, hostile headers from ../shared/hostile, and the exit-code
// contract of every subcommand (0 success, 1 bad data, 2 usage), each through the executable with
// its time and peak memory measured.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fixtures.h"

using namespace isopoint::test;

extern char** environ;

namespace {

struct Outcome {
  int code = -1;         // exit status, or -1 for death by a signal
  std::string stdoutText, stderrText;
  double seconds = 0;
  long peakKiB = 0;      // the child's peak resident memory
};

// Runs the executable directly (no shell) with stdout and stderr to files, measuring its peak
// memory with wait4; kills it after `limitSeconds`.
Outcome runMeasured(const std::vector<std::string>& args, const std::string& scratch, double limitSeconds = 30) {
  const std::string out = scratch + "/stdout.txt", err = scratch + "/stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> argv = {ISOPOINT_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  pid_t pid = 0;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(posix_spawn(&pid, ISOPOINT_EXE, &actions, nullptr, cargv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  Outcome r;
  int status = 0;
  struct rusage usage{};
  for (;;) {
    pid_t done = wait4(pid, &status, WNOHANG, &usage);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (done == pid) break;
    if (r.seconds > limitSeconds) {
      kill(pid, SIGKILL);
      wait4(pid, &status, 0, &usage);
      break;
    }
    usleep(10000);
  }
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peakKiB = usage.ru_maxrss;
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.stdoutText = slurp(out);
  r.stderrText = slurp(err);
  return r;
}

std::string describe(const Outcome& r) {
  return "exit " + std::to_string(r.code) + " after " + std::to_string(r.seconds) + " s, stderr: " + r.stderrText;
}

}  // namespace

TEST(Robustness, SpecialFilesAreRefusedAtOnceWhereverAHeaderNamesThem) {
  TempFolder dir("robust_fifo");
  auto fifo = [&](const std::string& name) {
    const std::string p = dir.path(name);
    EXPECT_EQ(mkfifo(p.c_str(), 0600), 0) << p;
    return p;
  };
  fifo("pipe.raw");
  fifo("pipe.img");
  fifo("slice.2");
  const std::string nrrdHead = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 3\nencoding: raw\n";
  struct Case {
    std::string input, named;  // what to read, and the path the message must name
  };
  std::vector<Case> cases = {
      {dir.file("data.nhdr", nrrdHead + "data file: pipe.raw\n"), "its data file 'pipe.raw'"},
      {dir.file("skip.nhdr", nrrdHead + "byte skip: -1\ndata file: pipe.raw\n"), "its data file 'pipe.raw'"},
      {dir.file("series.nhdr", nrrdHead + "data file: slice.%d 1 3 1\n"), "its data file 'slice.2'"},
      {dir.file("meta.mhd", "NDims = 3\nDimSize = 4 4 3\nElementType = MET_UCHAR\nElementDataFile = pipe.raw\n"),
       "its ElementDataFile 'pipe.raw'"},
      {fifo("direct.nrrd"), "direct.nrrd"},
      {"/dev/zero", "/dev/zero"},
  };
  dir.file("slice.1", std::string(16, 'a'));
  dir.file("slice.3", std::string(16, 'a'));
  // A NIfTI-1 pair: a valid .hdr whose .img is a FIFO.
  std::string hdr(348, '\0');
  auto put32 = [&](std::size_t at, std::int32_t v) { std::memcpy(&hdr[at], &v, 4); };
  auto put16 = [&](std::size_t at, std::int16_t v) { std::memcpy(&hdr[at], &v, 2); };
  auto putf = [&](std::size_t at, float v) { std::memcpy(&hdr[at], &v, 4); };
  put32(0, 348);
  put16(40, 3), put16(42, 4), put16(44, 4), put16(46, 3);
  put16(70, 2), put16(72, 8);  // uint8
  for (int a = 1; a <= 3; ++a) putf(76 + 4 * a, 1.0f);
  std::memcpy(&hdr[344], "ni1\0", 4);
  cases.push_back({dir.file("pipe.hdr", hdr), "its samples file 'pipe.img'"});
  for (const Case& c : cases)
    for (const char* command : {"info", "convert"}) {
      std::vector<std::string> args = {command, c.input};
      if (std::string(command) == "convert") args.push_back(dir.path("out.nrrd"));
      const Outcome r = runMeasured(args, dir.path(""), 10);
      EXPECT_EQ(r.code, 1) << c.input << ": " << describe(r);
      EXPECT_LT(r.seconds, 5.0) << c.input;
      EXPECT_NE(r.stderrText.find(c.named), std::string::npos) << c.input << ": " << r.stderrText;
      EXPECT_NE(r.stderrText.find("not a regular file"), std::string::npos) << c.input << ": " << r.stderrText;
      EXPECT_FALSE(std::filesystem::exists(dir.path("out.nrrd")));
    }
}

TEST(Robustness, SymbolicLinkLoopsAndDirectoriesAreNamedForWhatTheyAre) {
  TempFolder dir("robust_links");
  const std::string a = dir.path("a.nrrd"), b = dir.path("b.nrrd");
  ASSERT_EQ(symlink(b.c_str(), a.c_str()), 0);
  ASSERT_EQ(symlink(a.c_str(), b.c_str()), 0);
  Outcome r = runMeasured({"info", a}, dir.path(""));
  EXPECT_EQ(r.code, 1) << describe(r);
  EXPECT_NE(r.stderrText.find("a loop of symbolic links"), std::string::npos) << r.stderrText;
  std::filesystem::create_directories(dir.path("folder.nii"));
  std::ofstream(dir.path("folder.nii/x"), std::ios::binary) << "x";
  r = runMeasured({"info", dir.path("folder.nii")}, dir.path(""));
  EXPECT_EQ(r.code, 1) << describe(r);  // a folder is read as a DICOM series: it has none
  EXPECT_NE(r.stderrText.find("without DICOM images"), std::string::npos) << r.stderrText;
}

TEST(Robustness, SharedHostileHeadersEndInSecondsWithinMemory) {
  const std::string hostile = std::string(ISOPOINT_TEST_DATA) + "/../hostile";
  if (!std::filesystem::exists(hostile + "/pctwidth.nhdr")) GTEST_SKIP() << "../shared/hostile is absent";
  TempFolder dir("robust_shared");
  struct Case {
    std::string file, reason;
  };
  // pctwidth.nhdr ran for minutes padding a 999999999-digit field; gz4g.nrrd allocated 4 GB
  // before learning that its 30 KB stream was short.
  for (const Case& c : {Case{"pctwidth.nhdr", "field width"}, Case{"gz4g.nrrd", "at most 29.6 MiB can inflate"}})
    for (const char* command : {"info", "convert"}) {
      std::vector<std::string> args = {command, hostile + "/" + c.file};
      if (std::string(command) == "convert") args.push_back(dir.path("out.nrrd"));
      const Outcome r = runMeasured(args, dir.path(""));
      EXPECT_EQ(r.code, 1) << c.file << ": " << describe(r);
      EXPECT_LT(r.seconds, 10.0) << c.file;
      EXPECT_LT(r.peakKiB, 600 * 1024) << c.file;  // the process at rest is ~190 MB (Mesa, OpenVDB, GDCM loaded)
      EXPECT_NE(r.stderrText.find(c.file), std::string::npos) << r.stderrText;
      EXPECT_NE(r.stderrText.find(c.reason), std::string::npos) << r.stderrText;
      EXPECT_FALSE(std::filesystem::exists(dir.path("out.nrrd")));
    }
}

TEST(Robustness, EverySubcommandKeepsTheExitCodeContract) {
  TempFolder dir("robust_codes");
  const std::string missing = dir.path("missing.nrrd"), good = "synthetic:sphere,n=12";
  const std::string folderNamedLikeAnImage = dir.path("folder.png");
  std::filesystem::create_directories(folderNamedLikeAnImage);
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string says;  // what stderr must hold
  };
  const std::vector<Case> cases = {
      {{"render", good, "--size", "8x8", "--nosuch"}, 2, "isopoint render: The following argument was not expected: --nosuch"},
      {{"render", good, "--size", "8x8", "--fov", "nan"}, 2, "isopoint render: --fov: 'nan' is not a finite number"},
      {{"render", good, "--size", "8x8", "--iso", "inf"}, 2, "isopoint render: --iso: 'inf' is not a finite number"},
      {{"render", good, "--size", "8x8", "--h", "-nan"}, 2, "'-nan' is not a finite number"},
      {{"render", good, "--size", "8x8", "--fov", "200"}, 2, "isopoint render: --fov"},
      {{"render", good, "--size", "8x8", "--camera", "azimuth=nan"}, 2, "isopoint render: --camera azimuth"},
      {{"render", good, "--method", "bogus"}, 2, "isopoint render: --method"},
      {{"render", missing}, 1, "isopoint render: " + missing + ": no such file"},
      {{"render", good, "--size", "8x8", "-o", folderNamedLikeAnImage}, 1, "is a directory; give a file name"},
      {{"render", good, "--size", "8x8", "-o", dir.file("plain.txt", "x") + "/out.png"}, 1, "plain.txt is not a folder"},
      {{"info", good, "--nosuch"}, 2, "isopoint info: The following argument was not expected"},
      {{"info"}, 2, "isopoint info: input is required"},
      {{"info", missing}, 1, "isopoint info: " + missing + ": no such file"},
      {{"info", good, "--crop", "0,0,0,50,5,5"}, 1, "isopoint info: synthetic:sphere,n=12: --crop 0,0,0,50,5,5"},
      {{"convert", good}, 2, "isopoint convert: output is required"},
      {{"convert", missing, dir.path("o.nrrd")}, 1, "isopoint convert: " + missing + ": no such file"},
      {{"convert", good, dir.path("o.xyz")}, 1, "cannot write this format"},
      {{"bench", "--suite", "huge"}, 2, "isopoint bench: --suite"},
      {{"bench", "--frames", "nan"}, 2, "isopoint bench: --frames"},
      {{"view", good, "--interactive-ms", "nan"}, 2, "isopoint view: --interactive-ms: 'nan' is not a finite number"},
      {{"nosuchcommand"}, 2, "isopoint: A subcommand is required"},
      {{}, 2, "isopoint: A subcommand is required"},
  };
  for (const Case& c : cases) {
    const Outcome r = runMeasured(c.args, dir.path(""));
    std::string line;
    for (const std::string& a : c.args) line += a + " ";
    EXPECT_EQ(r.code, c.code) << line << ": " << describe(r);
    EXPECT_NE(r.stderrText.find(c.says), std::string::npos) << line << ": " << r.stderrText;
  }
  for (const std::vector<std::string>& ok :
       {std::vector<std::string>{"render", good, "--size", "8x8"}, {"info", good}, {"convert", good, dir.path("ok.nrrd")},
        {"render", "--help"}, {"--help"}}) {
    const Outcome r = runMeasured(ok, dir.path(""));
    EXPECT_EQ(r.code, 0) << ok.front() << ": " << describe(r);
  }
}

TEST(Robustness, InfoReportsAReadFailureOnStderrAfterTheHeader) {
  TempFolder dir("robust_info");
  const std::string file =
      dir.file("short.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n" + std::string(20, '\x1f'));
  const Outcome r = runMeasured({"info", file}, dir.path(""));
  EXPECT_EQ(r.code, 1) << describe(r);
  EXPECT_NE(r.stdoutText.find("dims         4 x 4 x 4"), std::string::npos) << r.stdoutText;  // the header is printed
  EXPECT_NE(r.stderrText.find(file), std::string::npos) << r.stderrText;                      // and the failure named
  EXPECT_EQ(r.stdoutText.find("not read"), std::string::npos) << r.stdoutText;
}

TEST(Robustness, ATruncatedNiftiSaysWhatItNeedsInAll) {
  TempFolder dir("robust_nifti");
  std::string nii(352 + 64 - 1, '\0');  // 4x4x4 uint8 after a 352-byte header, one byte short
  auto put32 = [&](std::size_t at, std::int32_t v) { std::memcpy(&nii[at], &v, 4); };
  auto put16 = [&](std::size_t at, std::int16_t v) { std::memcpy(&nii[at], &v, 2); };
  auto putf = [&](std::size_t at, float v) { std::memcpy(&nii[at], &v, 4); };
  put32(0, 348);
  put16(40, 3), put16(42, 4), put16(44, 4), put16(46, 4);
  put16(70, 2), put16(72, 8);
  for (int a = 1; a <= 3; ++a) putf(76 + 4 * a, 1.0f);
  putf(108, 352.0f);
  std::memcpy(&nii[344], "n+1\0", 4);
  const std::string file = dir.file("short.nii", nii);
  const Outcome r = runMeasured({"info", file}, dir.path(""));
  EXPECT_EQ(r.code, 1) << describe(r);
  EXPECT_NE(r.stderrText.find("the samples need 64 bytes after its first 352 bytes (416 in all), the file has 415 bytes"),
            std::string::npos)
      << r.stderrText;
}
