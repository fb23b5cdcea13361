// The worker's side of volumes/isolated_reader.h: what the forked child runs. Internal to volumes/.
#pragma once

#include <sys/types.h>

#include <functional>
#include <memory>
#include <string>

#include "volumes/isolated_reader.h"

namespace isopoint::worker {

/// Makes the forked child a worker (its own stdio, default signal actions, no descriptor of the
/// parent's but `socket`, limits) and runs the reader: the header phase, then one slice per
/// request until the parent closes its end. Never returns: the worker ends with _exit.
[[noreturn]] void runReaderWorker(int socket, int diagnostics, pid_t parent, const std::string& input,
                                  const IsolationSettings& settings,
                                  const std::function<std::unique_ptr<TrustingReader>()>& makeReader);

}  // namespace isopoint::worker
