// The parent's side of volumes/isolated_reader.h: starts the worker (the reader program, or a
// fork running volumes/reader_worker.h), receives its messages (volumes/worker_protocol.h) under
// the stall deadline, and turns however the worker ended into a VolumeError.
#include "volumes/isolated_reader.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "volumes/load.h"
#include "volumes/reader_worker.h"
#include "volumes/worker_protocol.h"

namespace isopoint {

namespace {

using worker::Allowance;
using worker::Frame;
using worker::kMaxControlMessage;
using worker::Message;

// How much of the worker's stderr the parent keeps: its end (an assertion's text), and its start,
// where a sanitizer's report names what it found (its stack trace may be longer than the tail).
constexpr std::size_t kDiagnosticTail = 8192;
constexpr std::size_t kDiagnosticHead = 4096;

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

/// A worker that stalled is worth one new worker: a bare fork could stall on a lock another thread
/// of the parent held (seen in the sanitizer build, whose allocator does not guard fork, before
/// the reader program replaced the fork for the real readers), and any worker on a transient block.
/// A file that blocks the reader stalls the second one too.
class StalledInHeader : public VolumeError {
 public:
  using VolumeError::VolumeError;
};
class StalledInSlices : public VolumeError {
 public:
  using VolumeError::VolumeError;
};

/// How a worker process starts in the child of the fork; never returns.
using WorkerStart = std::function<void(int socket, int diagnostics, pid_t parent)>;

/// A worker process from fork to reaping: sends requests, receives messages under the stall
/// deadline, and turns however the worker ended into a VolumeError.
class WorkerProcess {
 public:
  /// Forks; the child runs `start`. `request`, when not empty, is the first thing sent.
  WorkerProcess(const std::string& input, const IsolationSettings& settings, const WorkerStart& start, const std::string& request)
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
      start(sv[1], diag[1], parent);
      _exit(127);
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
    lastProgress_ = phaseStart_ = std::chrono::steady_clock::now();
    phaseCpuSeconds_ = settings_.headerCpuSeconds;
    if (!request.empty() && !worker::sendAll(socket_, request.data(), request.size())) ended();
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
      return worker::unpackHeader(payload);
    } catch (const std::exception& e) {
      malformed(e.what());
    }
  }

  /// Asks for native slice k and reads it into out (`count` floats).
  void readSlice(int k, float* out, std::size_t count) {
    samplesAsked_ = true;
    if (!worker::sendAll(socket_, &k, sizeof k)) ended();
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
            worker::Unpacker u(payload);
            if (type == Message::Reading) {
              current_ = u.str();
            } else {
              allowance_ = u.u64();
              allowanceKind_ = Allowance(std::min<std::uint8_t>(u.u8(), std::uint8_t(Allowance::Budget)));
              cpuSeconds_ = u.f64();
              phaseCpuSeconds_ = cpuSeconds_;  // a new phase: its own wall-clock deadline
              phaseStart_ = std::chrono::steady_clock::now();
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
      // The wall-clock deadline: a worker that alternates computing with waiting meets neither
      // the CPU limit nor the stall timeout. A phase may take three times its CPU allowance plus
      // the stall timeout in all (slack for a worker that shares a loaded machine).
      const double deadline = 3.0 * phaseCpuSeconds_ + settings_.stallSeconds;
      if (std::chrono::duration<double>(now - phaseStart_).count() >= deadline) {
        reap(true);
        throw VolumeError(subject(), settings_.reader + " did not finish within " + seconds(deadline) +
                                         " s (wall clock) and was stopped; the file is corrupt or is not a regular file");
      }
      if (std::chrono::duration<double>(now - lastProgress_).count() >= settings_.stallSeconds) {
        reap(true);
        const std::string why = settings_.reader + " made no progress for " + seconds(settings_.stallSeconds) +
                                " s (no data, no CPU time) and was stopped; the file is corrupt or is not a regular file";
        if (!samplesAsked_) throw StalledInHeader(subject(), why);
        throw StalledInSlices(subject(), why);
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
      if (diagnosticHead_.size() < kDiagnosticHead)
        diagnosticHead_.append(buf, std::min(std::size_t(r), kDiagnosticHead - diagnosticHead_.size()));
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

  // The first line of a sanitizer's report, else the last line the worker printed (an assertion's
  // text), as "; it printed: ...". A failed assert() reads "prog: path/file.cxx:230: signature:
  // Assertion `x' failed.": kept as "file.cxx:230: Assertion `x' failed.".
  [[nodiscard]] std::string lastWords() const {
    // A sanitizer's report (in the sanitizer build): its first line says what it found.
    const std::size_t error = diagnosticHead_.find("ERROR: ");
    if (error != std::string::npos && diagnosticHead_.find("Sanitizer", error) != std::string::npos) {
      const std::size_t eol = diagnosticHead_.find('\n', error);
      return "; it printed: " + diagnosticHead_.substr(error, std::min<std::size_t>(eol == std::string::npos ? 400 : eol - error, 400));
    }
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
                          "Sanitizer: allocator is out of memory", "Sanitizer failed to allocate", "libFuzzer: out-of-memory"})
      if (diagnostic_.find(s) != std::string::npos || diagnosticHead_.find(s) != std::string::npos) return true;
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
  std::string diagnostic_;      // the tail of its stderr
  std::string diagnosticHead_;  // and its start
  std::uint64_t allowance_ = 0;
  Allowance allowanceKind_ = Allowance::Header;
  double cpuSeconds_ = 0;
  bool samplesAsked_ = false;
  std::uint64_t lastCpu_ = 0;
  std::chrono::steady_clock::time_point lastProgress_;
  std::chrono::steady_clock::time_point phaseStart_;  ///< when the header, or the samples, phase began
  double phaseCpuSeconds_ = 0;                       ///< that phase's CPU allowance
};

class IsolatedSlices final : public SliceSource {
 public:
  IsolatedSlices(std::unique_ptr<WorkerProcess> worker, glm::ivec3 d, std::function<std::unique_ptr<WorkerProcess>()> respawn)
      : worker_(std::move(worker)), respawn_(std::move(respawn)) {
    dims = d;
  }
  void read(float* out) override {
    const std::size_t count = std::size_t(dims.x) * std::size_t(dims.y);
    try {
      worker_->readSlice(k_, out, count);
    } catch (const StalledInSlices&) {
      // Once per volume, a new worker takes over at this slice (its header read and dropped); a
      // second stall is the file's and ends the load (a StalledInSlices is a VolumeError).
      if (respawned_) throw;
      respawned_ = true;
      worker_ = respawn_();
      (void)worker_->header();
      worker_->readSlice(k_, out, count);
    }
    ++k_;
  }
  void skip() override { ++k_; }  // the worker reads any slice asked for: nothing to pass over

 private:
  std::unique_ptr<WorkerProcess> worker_;
  std::function<std::unique_ptr<WorkerProcess>()> respawn_;
  bool respawned_ = false;
  int k_ = 0;
};

// The child's side of a reader-program worker: only async-signal-safe calls between the fork and
// the exec (the parent may have other threads). The program finds its socket at descriptor 3,
// its diagnostics on stdout and stderr, and the parent's pid in argv.
[[noreturn]] void execReaderProgram(int socket, int diagnostics, const char* program, char* const argv[]) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // kept across the exec: the worker dies with this thread
  const int s = fcntl(socket, F_DUPFD, 10), d = fcntl(diagnostics, F_DUPFD, 10);
  if (s < 0 || d < 0) _exit(127);
  const int null = open("/dev/null", O_RDONLY);
  if (null >= 0) dup2(null, 0);
  dup2(d, 1);
  dup2(d, 2);
  dup2(s, 3);  // dup2 clears close-on-exec on the copies
  close_range(4, ~0u, 0);
  execv(program, argv);
  static const char failed[] = "cannot run the reader program (execv failed)\n";
  (void)!write(2, failed, sizeof failed - 1);
  _exit(127);
}

OpenedVolume openWith(const std::string& input, const IsolationSettings& settings, const WorkerStart& start, const std::string& request) {
  // By value: the slices keep it to replace a stalled worker after this returns.
  const std::function<std::unique_ptr<WorkerProcess>()> spawn = [input, settings, start, request] {
    return std::make_unique<WorkerProcess>(input, settings, start, request);
  };
  auto worker = spawn();
  IsolatedHeader h;
  try {
    h = worker->header();
  } catch (const StalledInHeader&) {
    // Once more: a second stall is the file's (the worker then blocks on what it reads).
    worker = spawn();
    h = worker->header();
  }
  OpenedVolume v;
  v.header = std::move(h.header);
  v.slices = std::make_unique<IsolatedSlices>(std::move(worker), v.header.dims, spawn);
  return v;
}

}  // namespace

const std::string& readerProgram() {
  static const std::string program = [] {
    namespace fs = std::filesystem;
    std::vector<fs::path> candidates;
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      candidates.push_back(self.parent_path() / "isopoint-reader");
      candidates.push_back(self.parent_path().parent_path() / ISOPOINT_INSTALLED_LIBEXEC / "isopoint-reader");
    }
    candidates.emplace_back(ISOPOINT_READER_PROGRAM);  // this build's, for its tests
    for (const fs::path& c : candidates)
      if (fs::is_regular_file(c, ec) && access(c.c_str(), X_OK) == 0) return c.string();
    return std::string();
  }();
  return program;
}

OpenedVolume openIsolated(const std::string& input, const IsolationSettings& settings, const ReaderRequest& request) {
  const std::string& program = readerProgram();
  if (program.empty())
    throw VolumeError(input, std::string("cannot start ") + settings.reader + ": its program isopoint-reader is neither beside isopoint, nor in " +
                                 ISOPOINT_INSTALLED_LIBEXEC + ", nor at " + ISOPOINT_READER_PROGRAM);
  // Everything the child needs, made before the fork: after it only system calls run.
  const std::string parent = std::to_string(getpid());
  const WorkerStart start = [&program, parent](int socket, int diagnostics, pid_t) {
    const char* argv[] = {"isopoint-reader", "--worker", parent.c_str(), nullptr};
    execReaderProgram(socket, diagnostics, program.c_str(), const_cast<char* const*>(argv));
  };
  return openWith(input, settings, start, worker::packRequest(input, settings, request));
}

OpenedVolume openIsolatedForked(const std::string& input, const IsolationSettings& settings,
                                const std::function<std::unique_ptr<TrustingReader>()>& makeReader) {
  const WorkerStart start = [input, settings, makeReader](int socket, int diagnostics, pid_t parent) {
    worker::runReaderWorker(socket, diagnostics, parent, input, settings, makeReader);
  };
  return openWith(input, settings, start, std::string());
}

}  // namespace isopoint
