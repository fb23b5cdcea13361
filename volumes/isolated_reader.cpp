// The worker process behind openIsolated (isolated_reader.h) and the protocol it speaks.
//
// One AF_UNIX stream socket pair joins parent and worker (a socket rather than two pipes so the
// parent can send with MSG_NOSIGNAL: a dead worker is an error code, never a SIGPIPE in isopoint).
//   worker -> parent, frames {u32 type, u32 0, u64 length} + payload:
//     Reading{file}                   the file the reader works on now (progress; failures name it)
//     Limits{bytes, kind, cpu s}      the allowance now in force (what a failure message quotes)
//     Header{IsolatedHeader}          end of the header phase; the worker then waits
//     Slice{dims.x * dims.y floats}   the slice asked for
//     Error{text}                     the reader's exception, verbatim; the worker exits
//     OutOfMemory{}                   an allocation failed under the allowance; the worker exits
//   parent -> worker: Read{i32 k}, one per slice. The first is the go-ahead: the parent has
//   checked the memory budget on the header, and only now does the worker read samples. The
//   parent closing its end means "done": the worker exits.
// A pipe carries the worker's stdout and stderr; the parent keeps its tail for the message when
// the worker dies (an assertion's text). The worker never writes to isopoint's own streams.
#include "volumes/isolated_reader.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <tbb/task_arena.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>

#include "volumes/load.h"

namespace isopoint {

namespace {

enum class Message : std::uint32_t { Reading = 1, Limits, Header, Slice, Error, OutOfMemory };

/// What an address-space allowance was derived from, for the message when it is exceeded.
enum class Allowance : std::uint8_t { Header, Samples, Budget };

struct Frame {
  std::uint32_t type = 0;
  std::uint32_t reserved = 0;
  std::uint64_t length = 0;
};

// A header, a file name or an error text; anything longer is a malformed message.
constexpr std::uint64_t kMaxControlMessage = 1 << 20;
// How much of the worker's stderr the parent keeps.
constexpr std::size_t kDiagnosticTail = 8192;

std::uint64_t saturatingAdd(std::uint64_t a, std::uint64_t b) { return a > ~b ? ~std::uint64_t(0) : a + b; }

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

// ---- the messages' payloads -------------------------------------------------------------------

class Packer {
 public:
  void u8(std::uint8_t v) { raw(&v, 1); }
  void i32(std::int32_t v) { raw(&v, 4); }
  void u64(std::uint64_t v) { raw(&v, 8); }
  void f64(double v) { raw(&v, 8); }
  void str(const std::string& s) {
    u64(s.size());
    bytes_.append(s);
  }
  [[nodiscard]] const std::string& bytes() const { return bytes_; }

 private:
  void raw(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

// Throws std::runtime_error on a payload shorter than what it promises.
class Unpacker {
 public:
  explicit Unpacker(const std::string& bytes) : bytes_(bytes) {}
  std::uint8_t u8() { std::uint8_t v; raw(&v, 1); return v; }
  std::int32_t i32() { std::int32_t v; raw(&v, 4); return v; }
  std::uint64_t u64() { std::uint64_t v; raw(&v, 8); return v; }
  double f64() { double v; raw(&v, 8); return v; }
  std::string str() {
    const std::uint64_t n = u64();
    if (n > bytes_.size() - pos_) throw std::runtime_error("a string runs past the message");
    std::string s = bytes_.substr(pos_, std::size_t(n));
    pos_ += std::size_t(n);
    return s;
  }
  [[nodiscard]] bool done() const { return pos_ == bytes_.size(); }

 private:
  void raw(void* p, std::size_t n) {
    if (n > bytes_.size() - pos_) throw std::runtime_error("the message is too short");
    std::memcpy(p, bytes_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& bytes_;
  std::size_t pos_ = 0;
};

void packVec(Packer& p, const glm::dvec3& v) {
  for (int a = 0; a < 3; ++a) p.f64(v[a]);
}
glm::dvec3 unpackVec(Unpacker& u) {
  glm::dvec3 v;
  for (int a = 0; a < 3; ++a) v[a] = u.f64();
  return v;
}

std::string packHeader(const IsolatedHeader& ih) {
  const VolumeHeader& h = ih.header;
  Packer p;
  p.str(h.format);
  for (int a = 0; a < 3; ++a) p.i32(h.dims[a]);
  p.str(h.sampleType);
  p.str(h.encoding);
  packVec(p, h.spacing);
  packVec(p, h.origin);
  for (int c = 0; c < 3; ++c) packVec(p, h.directions[c]);
  p.str(h.space);
  p.str(h.orientationSource);
  p.f64(h.slope);
  p.f64(h.intercept);
  p.u8(h.suggestedIso ? 1 : 0);
  p.f64(h.suggestedIso.value_or(0.0));
  p.u64(h.notes.size());
  for (const std::string& n : h.notes) p.str(n);
  p.u64(h.readerBytes);
  p.u64(ih.sampleBytes);
  p.f64(ih.sampleCpuSeconds);
  return p.bytes();
}

IsolatedHeader unpackHeader(const std::string& bytes) {
  Unpacker u(bytes);
  IsolatedHeader ih;
  VolumeHeader& h = ih.header;
  h.format = u.str();
  for (int a = 0; a < 3; ++a) h.dims[a] = u.i32();
  h.sampleType = u.str();
  h.encoding = u.str();
  h.spacing = unpackVec(u);
  h.origin = unpackVec(u);
  for (int c = 0; c < 3; ++c) h.directions[c] = unpackVec(u);
  h.space = u.str();
  h.orientationSource = u.str();
  h.slope = u.f64();
  h.intercept = u.f64();
  const bool hasIso = u.u8() != 0;
  const double iso = u.f64();
  if (hasIso) h.suggestedIso = iso;
  const std::uint64_t notes = u.u64();
  if (notes > bytes.size()) throw std::runtime_error("more notes than bytes");
  for (std::uint64_t i = 0; i < notes; ++i) h.notes.push_back(u.str());
  h.readerBytes = u.u64();
  ih.sampleBytes = u.u64();
  ih.sampleCpuSeconds = u.f64();
  if (!u.done()) throw std::runtime_error("bytes after the header");
  if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1) throw std::runtime_error("dims that are not positive");
  return ih;
}

// ---- the worker's side --------------------------------------------------------------------------

bool sendAll(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= std::size_t(w);
  }
  return true;
}

bool receiveAll(int fd, void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= std::size_t(r);
  }
  return true;
}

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

// The worker's virtual size: a fork inherits the parent's whole address space (its libraries,
// Mesa's and LLVM's mappings, a sanitizer's shadow), so an allowance is counted on top of it.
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

// Makes the forked child a worker. It runs only code that is safe after a fork in a process that
// may have had other threads (TBB's): no locks of the parent are taken on purpose, and everything
// below is plain system calls.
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
  outOfMemorySocket = socket;
  std::set_new_handler(reportOutOfMemory);
}

[[noreturn]] void runWorker(int socket, const std::string& input, const IsolationSettings& settings,
                            const std::function<std::unique_ptr<TrustingReader>()>& makeReader) {
  WorkerEnd link(socket, settings, input);
  // No TBB algorithm runs on the worker's own paths (the dense copy is a serial loop), but
  // OpenVDB's tree destructor uses tbb::parallel_for when it unwinds a failed read. The fork
  // copied none of the parent's TBB threads: in a one-thread arena such a loop runs on this
  // thread and never waits for workers that do not exist here.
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
    // _exit, not exit() nor a return: the worker is a copy of the parent, whose atexit handlers,
    // static destructors and unflushed stdio buffers are the parent's alone, and the reader is
    // never torn down (OpenVDB's tree destructor is where corrupt files crashed). The worker's
    // _exit calls are the one place library code ends a process.
    _exit(0);
  });
  _exit(0);
}

// ---- the parent's side ----------------------------------------------------------------------

/// A worker process from fork to reaping: sends requests, receives messages under the stall
/// deadline, and turns however the worker ended into a VolumeError.
class WorkerProcess {
 public:
  WorkerProcess(const std::string& input, const IsolationSettings& settings,
                const std::function<std::unique_ptr<TrustingReader>()>& makeReader)
      : input_(input), settings_(settings) {
    int sv[2], diag[2];
    // CLOEXEC: a program isopoint starts meanwhile (a popen) must not hold an end either.
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
      throw VolumeError(input, std::string("cannot start the reader's worker process (socketpair: ") + std::strerror(errno) + ")");
    if (pipe2(diag, O_CLOEXEC) != 0) {
      const int e = errno;
      close(sv[0]), close(sv[1]);
      throw VolumeError(input, std::string("cannot start the reader's worker process (pipe: ") + std::strerror(e) + ")");
    }
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      close(sv[0]);
      close(diag[0]);
      int socket = sv[1];
      becomeWorker(socket, diag[1], parent);
      runWorker(socket, input, settings, makeReader);
    }
    close(sv[1]);
    close(diag[1]);
    if (pid_ < 0) {
      const int e = errno;
      close(sv[0]), close(diag[0]);
      throw VolumeError(input, std::string("cannot start the reader's worker process (fork: ") + std::strerror(e) + ")");
    }
    socket_ = sv[0];
    diagnostics_ = diag[0];
    lastProgress_ = std::chrono::steady_clock::now();
  }
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess() {
    closeEnds();
    if (pid_ > 0) {
      kill(pid_, SIGKILL);  // it may be idle, waiting for a request: done with it either way
      int status = 0;
      while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }

  /// Waits for the end of the header phase.
  IsolatedHeader header() {
    const std::string payload = awaitMessage(Message::Header, nullptr, 0);
    try {
      return unpackHeader(payload);
    } catch (const std::exception& e) {
      malformed(e.what());
    }
  }

  /// Asks for native slice k and reads it into out (`count` floats).
  void readSlice(int k, float* out, std::size_t count) {
    samplesAsked_ = true;
    if (!sendAll(socket_, &k, sizeof k)) ended();
    (void)awaitMessage(Message::Slice, out, count * sizeof(float));
  }

 private:
  // Receives messages until one of `wanted` arrives; a Slice's payload goes straight to `out`,
  // which must hold exactly `bytes` (the parent never holds more than that one slice).
  std::string awaitMessage(Message wanted, void* out, std::size_t bytes) {
    for (;;) {
      Frame f;
      receive(&f, sizeof f);
      const Message type = Message(f.type);
      if (type == Message::Slice) {
        if (wanted != Message::Slice || f.length != bytes) malformed("a slice of " + std::to_string(f.length) + " bytes");
        receive(out, bytes);
        return {};
      }
      if (f.length > kMaxControlMessage) malformed("a message of " + std::to_string(f.length) + " bytes");
      std::string payload(std::size_t(f.length), '\0');
      receive(payload.data(), payload.size());
      switch (type) {
        case Message::Reading:
        case Message::Limits:
          try {
            Unpacker u(payload);
            if (type == Message::Reading) {
              current_ = u.str();
            } else {
              allowance_ = u.u64();
              allowanceKind_ = Allowance(std::min<std::uint8_t>(u.u8(), std::uint8_t(Allowance::Budget)));
              cpuSeconds_ = u.f64();
            }
          } catch (const std::exception& e) {
            malformed(e.what());
          }
          break;
        case Message::Header:
          if (wanted != Message::Header) malformed("a second header");
          return payload;
        case Message::Error:
          reap(false);
          throw VolumeError::relayed(payload);
        case Message::OutOfMemory:
          reap(false);
          throw VolumeError(subject(), outOfMemory());
        default: malformed("message type " + std::to_string(f.type));
      }
    }
  }

  // Reads exactly n bytes of the worker's stream, waiting under the stall deadline.
  void receive(void* out, std::size_t n) {
    char* p = static_cast<char*>(out);
    while (n > 0) {
      awaitReadable();
      const ssize_t r = ::read(socket_, p, n);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) ended();
      p += r;
      n -= std::size_t(r);
      lastProgress_ = std::chrono::steady_clock::now();
    }
  }

  // Polls the socket (and drains the worker's stderr meanwhile) until it is readable or at its
  // end. A worker that sends nothing and uses no CPU time for settings_.stallSeconds is blocked
  // (a FIFO, a lock a fork copied in its held state, a stuck read): it is killed and reaped.
  void awaitReadable() {
    for (;;) {
      pollfd fds[2] = {{socket_, POLLIN, 0}, {diagnostics_, POLLIN, 0}};
      const int rc = poll(fds, diagnostics_ >= 0 ? 2 : 1, 250);
      if (rc < 0 && errno != EINTR) malformed(std::string("poll failed: ") + std::strerror(errno));
      if (rc > 0 && diagnostics_ >= 0 && fds[1].revents) drainDiagnostics(false);
      if (rc > 0 && fds[0].revents) return;
      const std::uint64_t cpu = workerCpuTicks();
      const auto now = std::chrono::steady_clock::now();
      if (cpu != lastCpu_) lastCpu_ = cpu, lastProgress_ = now;
      if (std::chrono::duration<double>(now - lastProgress_).count() >= settings_.stallSeconds) {
        reap(true);
        throw VolumeError(subject(), settings_.reader + " made no progress for " + seconds(settings_.stallSeconds) +
                                         " s (no data, no CPU time) and was stopped; the file is corrupt or is not a regular file");
      }
    }
  }

  std::uint64_t workerCpuTicks() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t close = stat.rfind(')');
    if (close == std::string::npos) return lastCpu_;
    std::istringstream fields(stat.substr(close + 1));
    std::string field;
    std::uint64_t utime = 0, stime = 0;
    for (int i = 3; i <= 15 && fields >> field; ++i) {  // fields 14 and 15: utime, stime
      if (i == 14) utime = std::strtoull(field.c_str(), nullptr, 10);
      if (i == 15) stime = std::strtoull(field.c_str(), nullptr, 10);
    }
    return utime + stime;
  }

  // Reads what the worker wrote to stderr; `toEnd` after it exited (reads until EOF).
  void drainDiagnostics(bool toEnd) {
    char buf[4096];
    while (diagnostics_ >= 0) {
      const ssize_t r = ::read(diagnostics_, buf, sizeof buf);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        close(diagnostics_);
        diagnostics_ = -1;
        return;
      }
      diagnostic_.append(buf, std::size_t(r));
      if (diagnostic_.size() > kDiagnosticTail) diagnostic_.erase(0, diagnostic_.size() - kDiagnosticTail);
      if (!toEnd) return;
    }
  }

  // The worker closed its end: it has ended (or is ending). Reaps it and throws why.
  [[noreturn]] void ended() {
    reap(false);
    throw VolumeError(subject(), endText());
  }

  [[noreturn]] void malformed(const std::string& what) {
    reap(true);
    throw VolumeError(subject(), settings_.reader + " sent a malformed message (" + what + ")");
  }

  // Waits for the worker's exit (killing it first, or when it lingers after closing its end)
  // and keeps its status; reads its stderr to the end.
  void reap(bool killFirst) {
    closeEnds(false);
    if (pid_ <= 0) return;
    if (killFirst) kill(pid_, SIGKILL);
    for (int waited = 0;; ++waited) {
      const pid_t r = waitpid(pid_, &status_, killFirst ? 0 : WNOHANG);
      if (r == pid_) break;
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) {  // ECHILD: reaped elsewhere (SIGCHLD ignored); nothing to learn
        status_ = -1;
        break;
      }
      if (waited == 500) kill(pid_, SIGKILL), killFirst = true;  // 5 s after it closed its socket
      usleep(10000);
    }
    pid_ = -1;
    drainDiagnostics(true);
  }

  void closeEnds(bool diagnosticsToo = true) {
    if (socket_ >= 0) close(socket_);
    socket_ = -1;
    if (diagnosticsToo && diagnostics_ >= 0) close(diagnostics_), diagnostics_ = -1;
  }

  [[nodiscard]] std::string subject() const { return current_.empty() ? input_ : current_; }

  [[nodiscard]] std::string allowanceText() const {
    switch (allowanceKind_) {
      case Allowance::Header: return "what reading the header may take";
      case Allowance::Samples: return "what the header says reading the samples takes";
      case Allowance::Budget: return "the memory budget, --max-memory";
    }
    return "its allowance";
  }

  [[nodiscard]] std::string outOfMemory() const {
    return settings_.reader + " needed more than " + formatBytes(double(allowance_)) + " (" + allowanceText() +
           ") and was stopped; the file is corrupt" + (allowanceKind_ == Allowance::Budget ? " or needs a larger --max-memory" : "");
  }

  // The last line the worker printed (an assertion's text), as "; it printed: ...". A failed
  // assert() reads "prog: path/file.cxx:230: signature: Assertion `x' failed.": kept as
  // "file.cxx:230: Assertion `x' failed.".
  [[nodiscard]] std::string lastWords() const {
    std::size_t end = diagnostic_.size();
    while (end > 0) {
      const std::size_t start = diagnostic_.rfind('\n', end - 1);
      const std::size_t from = start == std::string::npos ? 0 : start + 1;
      std::string line = diagnostic_.substr(from, end - from);
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
      if (!line.empty() && line.rfind("==", 0) != 0) return "; it printed: " + shortAssertion(line).substr(0, 400);
      if (start == std::string::npos) break;
      end = start;
    }
    return "";
  }

  static std::string shortAssertion(const std::string& line) {
    const std::size_t assertion = line.find("Assertion `"), afterProgram = line.find(": ");
    if (assertion == std::string::npos || afterProgram == std::string::npos || afterProgram > assertion) return line;
    std::string where = line.substr(afterProgram + 2);
    where = where.substr(0, where.find(": "));
    const std::size_t slash = where.rfind('/');
    return (slash == std::string::npos ? where : where.substr(slash + 1)) + ": " + line.substr(assertion);
  }

  // A sanitizer's or libFuzzer's allocator ends the process itself when an allocation fails
  // under RLIMIT_AS (operator new never gets to the new-handler in those builds): its report,
  // and only that report, is read as the worker running out of its allowance.
  [[nodiscard]] bool allocatorGaveUp() const {
    for (const char* s : {"Sanitizer: out of memory", "Sanitizer: requested allocation size", "allocation-size-too-big",
                          "Sanitizer: allocator is out of memory", "libFuzzer: out-of-memory"})
      if (diagnostic_.find(s) != std::string::npos) return true;
    return false;
  }

  [[nodiscard]] std::string endText() const {
    if (status_ == -1) return settings_.reader + " ended without a result";
    if (WIFSIGNALED(status_)) {
      const int sig = WTERMSIG(status_);
      const char* abbrev = sigabbrev_np(sig);
      const std::string name = abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
      if (sig == SIGSEGV || sig == SIGBUS || sig == SIGILL || sig == SIGFPE)
        return settings_.reader + " crashed on this file (" + name + ", " + strsignal(sig) + lastWords() + "); the file is corrupt";
      if (sig == SIGABRT) return settings_.reader + " aborted on this file (" + name + lastWords() + "); the file is corrupt";
      if (sig == SIGXCPU)
        return settings_.reader + " used more than " + seconds(cpuSeconds_) + " s of CPU time (" +
               (samplesAsked_ ? "its limit for the samples, from the header's size" : "its limit for the header") +
               ") and was stopped; the file is corrupt";
      if (sig == SIGKILL) return settings_.reader + " was killed (SIGKILL; is the system out of memory?)";
      return settings_.reader + " died on this file (" + name + ", " + strsignal(sig) + lastWords() + ")";
    }
    if (allocatorGaveUp()) return outOfMemory();
    if (WIFEXITED(status_) && WEXITSTATUS(status_) != 0)
      return settings_.reader + " stopped on this file without a result (exit status " + std::to_string(WEXITSTATUS(status_)) +
             lastWords() + ")";
    return settings_.reader + " ended without a result";
  }

  std::string input_;
  IsolationSettings settings_;
  pid_t pid_ = -1;
  int socket_ = -1, diagnostics_ = -1;
  int status_ = 0;
  std::string current_;     // the file the worker said it reads now
  std::string diagnostic_;  // the tail of its stderr
  std::uint64_t allowance_ = 0;
  Allowance allowanceKind_ = Allowance::Header;
  double cpuSeconds_ = 0;
  bool samplesAsked_ = false;
  std::uint64_t lastCpu_ = 0;
  std::chrono::steady_clock::time_point lastProgress_;
};

class IsolatedSlices final : public SliceSource {
 public:
  IsolatedSlices(std::unique_ptr<WorkerProcess> worker, glm::ivec3 d) : worker_(std::move(worker)) { dims = d; }
  void read(float* out) override { worker_->readSlice(k_++, out, std::size_t(dims.x) * std::size_t(dims.y)); }
  void skip() override { ++k_; }  // the worker reads any slice asked for: nothing to pass over

 private:
  std::unique_ptr<WorkerProcess> worker_;
  int k_ = 0;
};

}  // namespace

OpenedVolume openIsolated(const std::string& input, const IsolationSettings& settings,
                          const std::function<std::unique_ptr<TrustingReader>()>& makeReader) {
  auto worker = std::make_unique<WorkerProcess>(input, settings, makeReader);
  IsolatedHeader h = worker->header();
  OpenedVolume v;
  v.header = std::move(h.header);
  v.slices = std::make_unique<IsolatedSlices>(std::move(worker), v.header.dims);
  return v;
}

}  // namespace isopoint
