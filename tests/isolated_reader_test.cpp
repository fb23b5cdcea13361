// The worker process of volumes/isolated_reader.h, driven by scripted readers: what it delivers,
// and how each way of ending early (an exception, a signal, an abort, a memory or CPU limit, a
// stall, an exit) becomes a VolumeError naming the file; no worker outlives its volume.
#include <gtest/gtest.h>

#include <dirent.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "fixtures.h"
#include "volumes/isolated_reader.h"
#include "volumes/load.h"
#include "volumes/writers.h"

using namespace isopoint;
using isopoint::test::TempFolder;

namespace {

constexpr std::uint64_t kMiB = std::uint64_t(1) << 20;

// A reader whose phases are lambdas; the default header is 4 x 3 x 5 with values i + 10 j + 100 k.
struct ScriptedReader final : TrustingReader {
  std::function<void(WorkerLink&)> onHeader = [](WorkerLink&) {};
  std::function<void(int, WorkerLink&)> onSlice = [](int, WorkerLink&) {};
  std::uint64_t sampleBytes = 64 * kMiB;
  double sampleCpuSeconds = 10;

  IsolatedHeader readHeader(WorkerLink& link) override {
    onHeader(link);
    IsolatedHeader ih;
    ih.header.format = "scripted";
    ih.header.dims = {4, 3, 5};
    ih.header.spacing = {0.5, 0.25, 2.0};
    ih.header.origin = {-1.0, 2.0, 3.5};
    ih.header.directions = glm::dmat3(0, 1, 0, -1, 0, 0, 0, 0, 1);
    ih.header.space = "RAS";
    ih.header.suggestedIso = 0.25;
    ih.header.notes = {"first note", "second note"};
    ih.header.readerBytes = 12345;
    ih.sampleBytes = sampleBytes;
    ih.sampleCpuSeconds = sampleCpuSeconds;
    return ih;
  }
  void readSlice(int k, float* out, WorkerLink& link) override {
    onSlice(k, link);
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) out[j * 4 + i] = float(i + 10 * j + 100 * k);
  }
};

IsolationSettings settings() {
  IsolationSettings s;
  s.reader = "the scripted reader";
  s.budget = 512 * kMiB;
  s.headerBytes = 64 * kMiB;
  s.headerCpuSeconds = 10;
  s.stallSeconds = 5;
  return s;
}

OpenedVolume open(const ScriptedReader& script, const IsolationSettings& s = settings()) {
  return openIsolatedForked("scripted/input", s, [&] { return std::make_unique<ScriptedReader>(script); });
}

// What opening and reading every slice throws ("" when nothing), and how long it took.
struct Outcome {
  std::string message;
  double seconds = 0;
};
Outcome failureOf(const ScriptedReader& script, const IsolationSettings& s = settings()) {
  const auto start = std::chrono::steady_clock::now();
  Outcome o;
  try {
    OpenedVolume v = open(script, s);
    (void)assembleGrid(v, Sampling{});
  } catch (const VolumeError& e) {
    o.message = e.what();
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::size_t openDescriptors() {
  std::size_t n = 0;
  DIR* d = opendir("/proc/self/fd");
  while (dirent* e = readdir(d))
    if (e->d_name[0] != '.') ++n;
  closedir(d);
  return n;
}

void touch(std::vector<char>& v) {
  for (std::size_t i = 0; i < v.size(); i += 4096) v[i] = 1;
}

}  // namespace

TEST(IsolatedReader, DeliversTheHeaderAndTheSlicesAskedFor) {
  ScriptedReader script;
  OpenedVolume v = open(script);
  const VolumeHeader& h = v.header;
  EXPECT_EQ(h.format, "scripted");
  EXPECT_EQ(h.dims, glm::ivec3(4, 3, 5));
  EXPECT_EQ(h.spacing, glm::dvec3(0.5, 0.25, 2.0));
  EXPECT_EQ(h.origin, glm::dvec3(-1.0, 2.0, 3.5));
  EXPECT_EQ(h.directions, glm::dmat3(0, 1, 0, -1, 0, 0, 0, 0, 1));
  EXPECT_EQ(h.space, "RAS");
  ASSERT_TRUE(h.suggestedIso.has_value());
  EXPECT_EQ(*h.suggestedIso, 0.25);
  EXPECT_EQ(h.notes, (std::vector<std::string>{"first note", "second note"}));
  EXPECT_EQ(h.readerBytes, 12345u);
  // Slices 0 and 4 lie outside the crop: skipped, never asked for.
  Sampling crop;
  crop.crop = VoxelBox{{1, 0, 1}, {4, 3, 4}};
  const Grid g = assembleGrid(v, crop);
  ASSERT_EQ(g.dims, glm::ivec3(3, 3, 3));
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) EXPECT_EQ(g.at(i, j, k), float(i + 1 + 10 * j + 100 * (k + 1)));
}

TEST(IsolatedReader, RelaysTheReadersOwnErrorsVerbatim) {
  ScriptedReader header;
  header.onHeader = [](WorkerLink&) { throw VolumeError("some/file.vdb", "corrupt VDB file: 7 grids"); };
  EXPECT_EQ(failureOf(header).message, "some/file.vdb: corrupt VDB file: 7 grids");
  ScriptedReader slice;
  slice.onSlice = [](int k, WorkerLink& link) {
    link.reading("folder/slice" + std::to_string(k) + ".dcm");
    if (k == 2) throw std::runtime_error("a library's exception");
  };
  EXPECT_EQ(failureOf(slice).message, "folder/slice2.dcm: a library's exception");
}

TEST(IsolatedReader, ACrashNamesTheSignalAndTheFile) {
  ScriptedReader script;
  script.onSlice = [](int k, WorkerLink& link) {
    link.reading("folder/IM" + std::to_string(k));
    if (k == 3) std::raise(SIGSEGV);
  };
  const std::string m = failureOf(script).message;
  EXPECT_EQ(m.rfind("folder/IM3: the scripted reader crashed on this file (SIGSEGV", 0), 0u) << m;
  EXPECT_TRUE(has(m, "the file is corrupt")) << m;
}

TEST(IsolatedReader, AnAbortQuotesWhatTheWorkerPrinted) {
  ScriptedReader script;
  script.onHeader = [](WorkerLink&) {
    std::fprintf(stderr, "noise\nprog: ./src/gdcmReader.cxx:230: void f(): Assertion `stream.eof()' failed.\n");
    std::abort();
  };
  const std::string m = failureOf(script).message;
  EXPECT_TRUE(has(m, "scripted/input: the scripted reader aborted on this file (SIGABRT; it printed: gdcmReader.cxx:230: "
                     "Assertion `stream.eof()' failed.)"))
      << m;
}

// What a sanitizer prints when it ends a process: its finding first, then a stack trace that may be
// longer than the tail of stderr the parent keeps.
void printSanitizerReport(const char* finding) {
  std::fprintf(stderr, "=================================================================\n==123==ERROR: AddressSanitizer: %s\n", finding);
  for (int frame = 0; frame < 200; ++frame)
    std::fprintf(stderr, "    #%d 0x55 in std::vector<char, std::allocator<char> >::vector(unsigned long) /usr/include/c++/12/bits/stl_vector.h:332:9\n", frame);
  std::fprintf(stderr, "SUMMARY: AddressSanitizer: see above\n==123==ABORTING\n");
  std::fflush(stderr);
  _exit(1);
}

TEST(IsolatedReader, ASanitizersReportIsQuotedByItsFindingHoweverLongItsStack) {
  ScriptedReader finding;
  finding.onHeader = [](WorkerLink&) { printSanitizerReport("heap-use-after-free on address 0x602000000010"); };
  std::string m = failureOf(finding).message;
  EXPECT_TRUE(has(m, "scripted/input: the scripted reader stopped on this file without a result (exit status 1; it printed: "
                     "ERROR: AddressSanitizer: heap-use-after-free on address 0x602000000010)"))
      << m;
  // An allocation the sanitizer's allocator refused under the allowance is the allowance's.
  ScriptedReader outOfMemory;
  outOfMemory.onHeader = [](WorkerLink&) { printSanitizerReport("allocator is out of memory trying to allocate 0x40000000 bytes"); };
  m = failureOf(outOfMemory).message;
  EXPECT_TRUE(has(m, "the scripted reader needed more than 64.0 MiB (what reading the header may take)")) << m;
}

TEST(IsolatedReader, AnExitWithoutAResultSaysSo) {
  ScriptedReader script;
  script.onHeader = [](WorkerLink&) { _exit(3); };
  const std::string m = failureOf(script).message;
  EXPECT_TRUE(has(m, "scripted/input: the scripted reader stopped on this file without a result (exit status 3")) << m;
}

TEST(IsolatedReader, AnAllocationPastTheAllowanceEndsTheWorker) {
  ScriptedReader header;
  header.onHeader = [](WorkerLink&) {
    std::vector<char> big(std::size_t(1) << 30);
    touch(big);
  };
  std::string m = failureOf(header).message;
  EXPECT_TRUE(has(m, "the scripted reader needed more than 64.0 MiB (what reading the header may take)")) << m;
  // The samples' allowance comes from the header, and the budget caps it.
  ScriptedReader samples;
  samples.sampleBytes = 100 * kMiB;
  samples.onSlice = [](int, WorkerLink&) {
    std::vector<char> big(600 * kMiB);
    touch(big);
  };
  m = failureOf(samples).message;
  EXPECT_TRUE(has(m, "needed more than 100.0 MiB (what the header says reading the samples takes)")) << m;
  samples.sampleBytes = 4096 * kMiB;
  m = failureOf(samples).message;
  EXPECT_TRUE(has(m, "needed more than 512.0 MiB (the memory budget, --max-memory)")) << m;
  // ... and a reader that needs what it asked for is not stopped.
  samples.sampleBytes = 100 * kMiB;
  samples.onSlice = [](int k, WorkerLink&) {
    std::vector<char> fits(k == 0 ? 50 * kMiB : 0);
    touch(fits);
  };
  EXPECT_EQ(failureOf(samples).message, "");
}

TEST(IsolatedReader, AStalledWorkerIsKilledAfterItsDeadline) {
  ScriptedReader script;
  script.onSlice = [](int k, WorkerLink& link) {
    link.reading("folder/fifo");
    if (k == 1) pause();  // blocked, as on a FIFO: no data and no CPU time
  };
  IsolationSettings s = settings();
  s.stallSeconds = 1;
  const Outcome o = failureOf(script, s);
  EXPECT_TRUE(has(o.message, "folder/fifo: the scripted reader made no progress for 1 s (no data, no CPU time) and was stopped"))
      << o.message;
  EXPECT_LT(o.seconds, 5.0);
}

TEST(IsolatedReader, AWorkerStalledInItsHeaderIsStartedOnceMore) {
  // The first worker blocks before its header (as on a lock copied held by the fork); the second
  // finds the marker the first left and reads on.
  TempFolder dir("isolated_restart");
  const std::string marker = dir.path("stalled");
  ScriptedReader once;
  once.onHeader = [marker](WorkerLink&) {
    if (std::ifstream(marker)) return;
    std::ofstream(marker) << "1";
    pause();
  };
  IsolationSettings s = settings();
  s.stallSeconds = 1;
  const Outcome ok = failureOf(once, s);
  EXPECT_EQ(ok.message, "");
  EXPECT_TRUE(bool(std::ifstream(marker)));
  EXPECT_GE(ok.seconds, 0.9);
  // One that always blocks there is stopped after its second try.
  ScriptedReader always;
  always.onHeader = [](WorkerLink&) { pause(); };
  const Outcome o = failureOf(always, s);
  EXPECT_TRUE(has(o.message, "the scripted reader made no progress for 1 s (no data, no CPU time) and was stopped")) << o.message;
  EXPECT_GE(o.seconds, 1.9);
  EXPECT_LT(o.seconds, 8.0);
}

TEST(IsolatedReader, AWorkerStalledWhileReadingSlicesIsReplacedOnceAtThatSlice) {
  // The first worker blocks at slice 2 (as on a lock copied held by the fork, seen once in the
  // sanitizer build); the second reads its header again and goes on from slice 2, so every value
  // arrives. A slice that always blocks stops the load after the second worker's stall.
  TempFolder dir("isolated_restart_slices");
  const std::string marker = dir.path("stalled");
  ScriptedReader once;
  once.onSlice = [marker](int k, WorkerLink&) {
    if (k != 2 || std::ifstream(marker)) return;
    std::ofstream(marker) << "1";
    pause();
  };
  IsolationSettings s = settings();
  s.stallSeconds = 1;
  const auto start = std::chrono::steady_clock::now();
  OpenedVolume v = open(once, s);
  const Grid g = assembleGrid(v, Sampling{});
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.9);
  EXPECT_TRUE(bool(std::ifstream(marker)));
  ASSERT_EQ(g.dims, glm::ivec3(4, 3, 5));
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) ASSERT_EQ(g.at(i, j, k), float(i + 10 * j + 100 * k)) << i << "," << j << "," << k;
  ScriptedReader always;
  always.onSlice = [](int k, WorkerLink&) {
    if (k == 3) pause();
  };
  const Outcome o = failureOf(always, s);
  EXPECT_TRUE(has(o.message, "the scripted reader made no progress for 1 s (no data, no CPU time) and was stopped")) << o.message;
  EXPECT_GE(o.seconds, 1.9);
  EXPECT_LT(o.seconds, 8.0);
}

TEST(IsolatedReader, ASpinningWorkerMeetsItsCpuLimit) {
  ScriptedReader script;
  script.onHeader = [](WorkerLink&) {
    for (volatile std::uint64_t i = 0;; i = i + 1) {
    }
  };
  IsolationSettings s = settings();
  s.headerCpuSeconds = 1;
  const Outcome o = failureOf(script, s);
  EXPECT_TRUE(has(o.message, "the scripted reader used more than 1 s of CPU time (its limit for the header)")) << o.message;
  EXPECT_LT(o.seconds, 10.0);
}

TEST(IsolatedReader, AWorkerThatComputesAndWaitsByTurnsMeetsItsWallClockDeadline) {
  // Spinning 10 ms and sleeping 90 ms by turns, it never stalls for a second and uses a tenth of
  // a CPU: neither the stall timeout (1 s) nor the CPU limit (1 s) ends it within 4 s; the
  // deadline of three times the CPU allowance plus the stall timeout does, at 4 s.
  ScriptedReader script;
  script.onHeader = [](WorkerLink&) {
    for (;;) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(10);
      while (std::chrono::steady_clock::now() < until) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(90));
    }
  };
  IsolationSettings s = settings();
  s.headerCpuSeconds = 1;
  s.stallSeconds = 1;
  const Outcome o = failureOf(script, s);
  EXPECT_TRUE(has(o.message, "the scripted reader did not finish within 4 s (wall clock) and was stopped")) << o.message;
  EXPECT_GE(o.seconds, 3.9);
  EXPECT_LT(o.seconds, 8.0);
}

TEST(IsolatedReader, TheWorkerWritesNothingToIsopointsOwnStreams) {
  TempFolder dir("isolated_streams");
  ScriptedReader script;
  script.onHeader = [](WorkerLink&) {
    std::printf("worker output\n");
    std::fflush(stdout);
    std::fprintf(stderr, "worker noise\n");
  };
  const std::string captured = dir.path("stdout_stderr");
  std::fflush(stdout);
  std::fflush(stderr);
  const int saved1 = dup(1), saved2 = dup(2);
  const int file = ::open(captured.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(file, 1);
  dup2(file, 2);
  close(file);
  const std::string m = failureOf(script).message;
  dup2(saved1, 1);
  dup2(saved2, 2);
  close(saved1);
  close(saved2);
  EXPECT_EQ(m, "");
  std::ifstream in(captured);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()), "");
}

TEST(IsolatedReader, NoWorkerOutlivesItsVolume) {
  const std::size_t descriptors = openDescriptors();
  {  // done after the header, after one slice, after all of them, and after failures
    ScriptedReader script;
    OpenedVolume headerOnly = open(script);
    OpenedVolume oneSlice = open(script);
    std::vector<float> slice(12);
    oneSlice.slices->read(slice.data());
    EXPECT_EQ(slice[5], 11.0f);
    OpenedVolume all = open(script);
    (void)assembleGrid(all, Sampling{});
  }
  ScriptedReader crash;
  crash.onHeader = [](WorkerLink&) { std::raise(SIGBUS); };
  EXPECT_NE(failureOf(crash).message, "");
  ScriptedReader error;
  error.onSlice = [](int, WorkerLink&) { throw VolumeError("x", "y"); };
  EXPECT_EQ(failureOf(error).message, "x: y");
  EXPECT_EQ(openDescriptors(), descriptors);
  errno = 0;
  EXPECT_EQ(waitpid(-1, nullptr, WNOHANG), -1) << "a worker was left unreaped";
  EXPECT_EQ(errno, ECHILD);
}

// The processes whose parent is this one (field 4 of /proc/PID/stat).
std::vector<pid_t> childrenOfThisProcess() {
  std::vector<pid_t> children;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 1));
    std::string state;
    long ppid = 0;
    if (rest >> state >> ppid && ppid == long(getpid())) children.push_back(pid_t(std::stol(name)));
  }
  return children;
}

TEST(IsolatedReader, AVdbFileIsReadByTheReaderProgramStartedAfreshNotByAForkOfTheCaller) {
  // A fork of a process with other threads copies their locks and allocator state as they were:
  // the copy deadlocked, or under AddressSanitizer reported errors that were none. The worker of
  // the real readers is the reader program, started by exec, holding nothing of the caller's.
  TempFolder dir("isolated_program");
  Grid g;
  g.dims = {5, 4, 3};
  g.values.resize(g.voxelCount());
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) g.values[g.index(i, j, k)] = float(1 + i + 10 * j + 100 * k);
  const std::string file = dir.path("v.vdb");
  writeVolume(g, file);
  const std::vector<pid_t> before = childrenOfThisProcess();
  EXPECT_TRUE(before.empty());
  OpenedVolume v = openVolume(file, {});  // the worker has sent the header and waits for slices
  const std::vector<pid_t> workers = childrenOfThisProcess();
  ASSERT_EQ(workers.size(), 1u);
  const std::string proc = "/proc/" + std::to_string(workers[0]);
  EXPECT_EQ(std::filesystem::read_symlink(proc + "/exe").filename().string(), "isopoint-reader");
  std::ifstream cmdline(proc + "/cmdline");
  const std::string args((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
  EXPECT_EQ(args, std::string("isopoint-reader\0--worker\0", 25) + std::to_string(getpid()) + std::string(1, '\0'));
  const Grid back = assembleGrid(v, Sampling{});
  EXPECT_EQ(back.dims, g.dims);
  EXPECT_EQ(back.values, g.values);
}
