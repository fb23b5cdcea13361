// Parsers that trust their input (OpenVDB's, GDCM's) run in a worker process, so that a corrupt
// file that crashes, aborts, hangs or exhausts memory inside those libraries ends as a VolumeError
// naming the file and the reason instead of taking isopoint down (README "Hostile input"). The
// worker reads the header first and waits; the parent checks the memory budget on it, then asks
// for the z-slices one at a time, which the worker streams back through a socket.
//
// The worker is the reader program (app/reader_main.cpp, `isopoint-reader`), started with fork
// and exec: a fresh process. A bare fork of isopoint would copy whatever locks and allocator state
// its other threads (TBB's, OpenVDB's, llvmpipe's) held at that instant, and the copy could
// deadlock or, under AddressSanitizer, report memory errors that are none (both seen in CI).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "volumes/source.h"

namespace isopoint {

/// What a trusting reader says after its header: the header, and the limits its sample phase
/// runs under (derived from what the header says the samples need).
struct IsolatedHeader {
  VolumeHeader header;
  std::uint64_t sampleBytes = 0;  ///< address space the sample phase may add to the worker's own
  double sampleCpuSeconds = 0;    ///< CPU time the sample phase may take
};

/// The worker's end of the link, handed to the reader that runs in it.
class WorkerLink {
 public:
  virtual ~WorkerLink() = default;
  /// Names the file the reader works on from now on: a crash, a limit or a stall names it, and
  /// the message counts as progress.
  virtual void reading(const std::string& file) = 0;
  /// Raises the worker's address-space allowance to the whole memory budget, for a reader that
  /// cannot know what it needs before reading (a VDB without statistics reads its tree for its box).
  virtual void allowWholeBudget() = 0;
};

/// A parser that may trust its input. It is made and runs only inside the worker, single-threaded.
class TrustingReader {
 public:
  virtual ~TrustingReader() = default;
  /// The header phase; throws VolumeError naming the file and the reason.
  [[nodiscard]] virtual IsolatedHeader readHeader(WorkerLink& link) = 0;
  /// Native z-slice k, dims.x * dims.y floats, x fastest; throws VolumeError.
  virtual void readSlice(int k, float* out, WorkerLink& link) = 0;
};

/// How the worker of one input is limited and named.
struct IsolationSettings {
  std::string reader;              ///< as errors name it: "the DICOM reader (GDCM)"
  std::uint64_t budget = 0;        ///< --max-memory: no allowance exceeds it
  std::uint64_t headerBytes = 0;   ///< address space the header phase may add to the worker's own
  double headerCpuSeconds = 20;    ///< CPU time the header phase may take
  double stallSeconds = 20;        ///< a worker that sends nothing and uses no CPU this long is killed
};

/// A reader the reader program makes by name (volumes/reader_worker.cpp): its kind and its
/// arguments, packed with worker::Packer.
struct ReaderRequest {
  std::string kind;       ///< "vdb", "dicom"
  std::string arguments;  ///< what that kind's maker unpacks
};

/// Starts the reader program on `request`, which reads the header, and returns that header with
/// slices the worker reads on request. Whatever ends the worker early (its own exception,
/// verbatim; a signal, an abort, a limit or a stall, described) is thrown as a VolumeError naming
/// the file it was reading (or `input`) and the reason.
[[nodiscard]] OpenedVolume openIsolated(const std::string& input, const IsolationSettings& settings,
                                        const ReaderRequest& request);

/// The same with a worker that is a bare fork of this process running `makeReader`: for a
/// caller with no other threads (the tests' scripted readers), where a fork copies no lock held.
[[nodiscard]] OpenedVolume openIsolatedForked(const std::string& input, const IsolationSettings& settings,
                                              const std::function<std::unique_ptr<TrustingReader>()>& makeReader);

/// The reader program's path: `isopoint-reader` beside the executable, in an installed tree's
/// libexec/isopoint, or where this build put it; empty when none is found.
[[nodiscard]] const std::string& readerProgram();

}  // namespace isopoint
