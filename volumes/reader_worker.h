// The worker's side of volumes/isolated_reader.h: what the reader program (or a forked child)
// runs. Internal to volumes/ and app/reader_main.cpp.
#pragma once

#include <sys/types.h>

#include <functional>
#include <memory>
#include <string>

#include "volumes/isolated_reader.h"

namespace isopoint::worker {

/// Makes the process a worker (its own stdio, default signal actions, no descriptor of the
/// parent's but `socket`, limits) and runs the reader: the header phase, then one slice per
/// request until the parent closes its end. Never returns: the worker ends with _exit.
[[noreturn]] void runReaderWorker(int socket, int diagnostics, pid_t parent, const std::string& input,
                                  const IsolationSettings& settings,
                                  const std::function<std::unique_ptr<TrustingReader>()>& makeReader);

/// The reader program's main: reads the request (worker::packRequest) from `socket`, then runs
/// the worker with the reader it names. Never returns.
[[noreturn]] void runReaderProgram(int socket, pid_t parent);

/// What the parent sends the reader program first: u64 length, then the input, the settings and
/// the request.
[[nodiscard]] std::string packRequest(const std::string& input, const IsolationSettings& settings, const ReaderRequest& request);

/// The trusting reader a request names; throws std::runtime_error for
/// a kind it does not know or arguments that do not unpack.
[[nodiscard]] std::unique_ptr<TrustingReader> makeNamedReader(const ReaderRequest& request);
/// The makers of each kind, beside their readers (volumes/vdb.cpp, volumes/dicom.cpp).
[[nodiscard]] std::unique_ptr<TrustingReader> makeVdbReader(const std::string& arguments);
[[nodiscard]] std::unique_ptr<TrustingReader> makeDicomReader(const std::string& arguments);

}  // namespace isopoint::worker
