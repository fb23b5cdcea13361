#include "volumes/reader_worker.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <new>
#include <vector>

#include "volumes/load.h"
#include "volumes/worker_protocol.h"

// The sanitizers' death callback (sanitizer/common_interface_defs.h), declared weak: present only in
// a sanitizer build, where libFuzzer sets it to write the input it runs as a crash-* file.
extern "C" void __sanitizer_set_death_callback(void (*callback)()) __attribute__((weak));

namespace isopoint::worker {

namespace {

std::uint64_t saturatingAdd(std::uint64_t a, std::uint64_t b) { return a > ~b ? ~std::uint64_t(0) : a + b; }

// The socket the worker's out-of-memory handler reports on. Set only in the worker, after the
// fork: the handler below needs it and gets no argument.
int outOfMemorySocket = -1;

// The worker's new-handler: an allocation failed under RLIMIT_AS. Reported here, before the
// library that asked can swallow the bad_alloc (or go on with a short buffer), and the worker ends.
void reportOutOfMemory() {
  const Frame f{std::uint32_t(Message::OutOfMemory), 0, 0};
  (void)sendAll(outOfMemorySocket, &f, sizeof f);
  _exit(1);
}

// The worker's virtual size when it starts (the reader program's own libraries and a sanitizer's
// shadow; a bare fork's whole inherited address space): an allowance is counted on top of it.
std::uint64_t virtualSize() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * std::uint64_t(sysconf(_SC_PAGESIZE));
}

double cpuSecondsUsed() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

class WorkerEnd final : public WorkerLink {
 public:
  WorkerEnd(int socket, const IsolationSettings& settings, std::string input)
      : socket_(socket), settings_(settings), current_(std::move(input)), base_(virtualSize()) {}

  void reading(const std::string& file) override {
    current_ = file;
    Packer p;
    p.str(file);
    send(Message::Reading, p.bytes());
  }
  void allowWholeBudget() override { limit(settings_.budget, Allowance::Budget, cpu_); }

  /// Sets the address-space and CPU limits of the phase that starts, and tells the parent.
  void limit(std::uint64_t bytes, Allowance kind, double cpuSeconds) {
    if (bytes >= settings_.budget) bytes = settings_.budget, kind = Allowance::Budget;
    // The hard limit is the budget for every phase (or a lower one isopoint was started under);
    // only the soft limit moves.
    rlimit as{};
    getrlimit(RLIMIT_AS, &as);
    const auto within = [&](std::uint64_t v) { return as.rlim_max == RLIM_INFINITY ? rlim_t(v) : std::min(rlim_t(v), as.rlim_max); };
    as.rlim_max = within(saturatingAdd(base_, settings_.budget));
    as.rlim_cur = within(saturatingAdd(base_, bytes));
    setrlimit(RLIMIT_AS, &as);
    if (cpuSeconds != cpu_ || !cpuSet_) {
      rlimit cpu{};
      getrlimit(RLIMIT_CPU, &cpu);
      const rlim_t soft = rlim_t(std::ceil(cpuSecondsUsed() + cpuSeconds));
      cpu.rlim_cur = cpu.rlim_max == RLIM_INFINITY ? soft : std::min(soft, cpu.rlim_max);
      setrlimit(RLIMIT_CPU, &cpu);  // past it the kernel sends SIGXCPU, which ends the worker
      cpu_ = cpuSeconds;
      cpuSet_ = true;
    }
    Packer p;
    p.u64(bytes);
    p.u8(std::uint8_t(kind));
    p.f64(cpuSeconds);
    send(Message::Limits, p.bytes());
  }
  void sendHeader(const IsolatedHeader& h) { send(Message::Header, packHeader(h)); }
  void sendSlice(const std::vector<float>& slice) { send(Message::Slice, slice.data(), slice.size() * sizeof(float)); }
  void sendError(const std::string& text) { send(Message::Error, text.substr(0, kMaxControlMessage)); }
  /// The next slice the parent asks for; false when it has closed its end.
  bool nextRequest(int& k) { return receiveAll(socket_, &k, sizeof k); }
  [[nodiscard]] const std::string& current() const { return current_; }

 private:
  void send(Message type, const std::string& payload) { send(type, payload.data(), payload.size()); }
  void send(Message type, const void* data, std::size_t n) {
    const Frame f{std::uint32_t(type), 0, n};
    // A parent that stopped listening wants nothing more: end quietly.
    if (!sendAll(socket_, &f, sizeof f) || !sendAll(socket_, data, n)) _exit(1);
  }

  int socket_;
  IsolationSettings settings_;
  std::string current_;
  std::uint64_t base_;
  double cpu_ = 0;
  bool cpuSet_ = false;
};

// Makes this process a worker: the reader program, or a bare fork of a caller with no other
// threads. Everything below is plain system calls.
void becomeWorker(int& socket, int diagnostics, pid_t parent) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // the worker dies with the thread that forked it
  if (getppid() != parent) _exit(1);  // ... which may already be gone
  // Its two descriptors above stdio; every other descriptor of the parent's is closed, so that
  // the worker holds no end of another worker's socket (that worker would then never see EOF)
  // nor any file isopoint has open.
  const int moved = fcntl(socket, F_DUPFD, 3);
  if (moved < 0) _exit(1);
  socket = moved;
  const int null = open("/dev/null", O_RDONLY);
  if (null >= 0) dup2(null, 0);
  dup2(diagnostics, 1);  // stdout is isopoint's output (info's report): never the worker's
  dup2(diagnostics, 2);
  if (socket > 3) close_range(3, unsigned(socket - 1), 0);
  close_range(unsigned(socket + 1), ~0u, 0);
  // Default actions for the signals a crash, an abort or a limit raises: the parent reads them
  // from the exit status. Without this a sanitizer's or libFuzzer's handler, inherited from the
  // parent, would report the worker's death as an error of its own.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (int s : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGXCPU, SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(s, &dfl, nullptr);
  struct sigaction ignore = dfl;
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ignore, nullptr);  // a parent that stopped reading is an error code on send
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  const rlimit noCore{0, 0};
  setrlimit(RLIMIT_CORE, &noCore);  // a crash on a corrupt file is expected: no core file
  // A sanitizer's report in the worker (its allocator giving up under RLIMIT_AS) ends the worker,
  // and the parent reads that report as the reason: the callback libFuzzer set in the parent
  // would also write the fuzzer's input as a crash-* file, a finding that is none.
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
  outOfMemorySocket = socket;
  std::set_new_handler(reportOutOfMemory);
}

}  // namespace

[[noreturn]] void runReaderWorker(int socket, int diagnostics, pid_t parent, const std::string& input,
                                  const IsolationSettings& settings,
                                  const std::function<std::unique_ptr<TrustingReader>()>& makeReader) {
  becomeWorker(socket, diagnostics, parent);
  WorkerEnd link(socket, settings, input);
  // No TBB algorithm runs on the worker's own paths (the dense copy is a serial loop), but
  // OpenVDB's tree destructor uses tbb::parallel_for when it unwinds a failed read. In a
  // one-thread arena such a loop runs on this thread: it never waits for workers, which a bare
  // fork does not have (it copied none of the parent's threads).
  tbb::task_arena arena(1);
  arena.execute([&] {
    std::unique_ptr<TrustingReader> reader;
    try {
      link.limit(settings.headerBytes, Allowance::Header, settings.headerCpuSeconds);
      reader = makeReader();
      const IsolatedHeader h = reader->readHeader(link);
      link.sendHeader(h);
      std::vector<float> slice;
      int k = 0;
      while (link.nextRequest(k)) {
        if (slice.empty()) {  // the go-ahead: the parent's budget check has passed
          link.limit(h.sampleBytes, Allowance::Samples, h.sampleCpuSeconds);
          slice.resize(std::size_t(h.header.dims.x) * std::size_t(h.header.dims.y));
        }
        if (k < 0 || k >= h.header.dims.z) throw std::logic_error("slice " + std::to_string(k) + " was asked for, past the volume");
        reader->readSlice(k, slice.data(), link);
        link.sendSlice(slice);
      }
    } catch (const VolumeError& e) {
      link.sendError(e.what());
      _exit(1);
    } catch (const std::exception& e) {
      link.sendError(link.current() + ": " + e.what());
      _exit(1);
    } catch (...) {
      link.sendError(link.current() + ": the reader failed with an unknown exception");
      _exit(1);
    }
    // _exit, not exit() nor a return: a forked worker is a copy of the parent, whose atexit
    // handlers, static destructors and unflushed stdio buffers are the parent's alone; and in
    // either kind of worker the reader is never torn down (OpenVDB's tree destructor is where corrupt files crashed). The worker's
    // _exit calls are the one place library code ends a process.
    _exit(0);
  });
  _exit(0);
}

std::unique_ptr<TrustingReader> makeNamedReader(const ReaderRequest& request) {
  if (request.kind == "vdb") return makeVdbReader(request.arguments);
  if (request.kind == "dicom") return makeDicomReader(request.arguments);
  throw std::runtime_error("the reader program knows no reader '" + request.kind + "'");
}

std::string packRequest(const std::string& input, const IsolationSettings& settings, const ReaderRequest& request) {
  Packer p;
  p.str(input);
  p.str(settings.reader);
  p.u64(settings.budget);
  p.u64(settings.headerBytes);
  p.f64(settings.headerCpuSeconds);
  p.f64(settings.stallSeconds);
  p.str(request.kind);
  p.str(request.arguments);
  Packer framed;
  framed.str(p.bytes());
  return framed.bytes();
}

void runReaderProgram(int socket, pid_t parent) {
  std::string input;
  IsolationSettings settings;
  ReaderRequest request;
  try {
    std::uint64_t length = 0;
    if (!receiveAll(socket, &length, sizeof length)) _exit(1);  // the parent is gone
    // A DICOM series' file list is the longest request: 64 MiB is a million long paths.
    if (length > (std::uint64_t(64) << 20)) throw std::runtime_error("a request of " + std::to_string(length) + " bytes");
    std::string bytes(std::size_t(length), '\0');
    if (!receiveAll(socket, bytes.data(), bytes.size())) _exit(1);
    Unpacker u(bytes);
    input = u.str();
    settings.reader = u.str();
    settings.budget = u.u64();
    settings.headerBytes = u.u64();
    settings.headerCpuSeconds = u.f64();
    settings.stallSeconds = u.f64();
    request.kind = u.str();
    request.arguments = u.str();
    if (!u.done()) throw std::runtime_error("the request runs on");
  } catch (const std::exception& e) {
    // Before any reader runs: the parent reads this from the program's stderr and exit status.
    std::fprintf(stderr, "isopoint-reader: a malformed request (%s)\n", e.what());
    _exit(1);
  }
  runReaderWorker(socket, 2, parent, input, settings, [&request] { return makeNamedReader(request); });
}

}  // namespace isopoint::worker
