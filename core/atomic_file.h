// Outputs are never half-written: each is written to a temporary file beside its target and
// renamed onto it only when complete, so an existing output is replaced by a whole new one or not
// at all (README "Outputs").
#pragma once

#include <string>

namespace isopoint {

/// Throws std::runtime_error naming `path` unless a file can be written there: it is not a
/// directory, and its folder exists (or can be created) and is writable. Callers check before the
/// work that makes the output, so a bad target costs nothing.
void requireWritableTarget(const std::string& path);
/// A temporary path beside `path` (same folder, created if missing, same extension).
[[nodiscard]] std::string temporarySiblingPath(const std::string& path);
/// Renames the finished temporary file onto `path`; removes it and throws if that fails.
void commitTemporary(const std::string& temporary, const std::string& path);
/// Writes `bytes` to `path` through a temporary sibling.
void writeFileAtomically(const std::string& path, const std::string& bytes);

/// A temporary sibling of a target that is removed unless commit() renamed it onto the target
/// (an exception while writing leaves neither a partial target nor a stray temporary).
class PendingFile {
 public:
  /// Checks the target (requireWritableTarget) and names its temporary.
  explicit PendingFile(std::string target);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;
  [[nodiscard]] const std::string& path() const { return temporary_; }
  void commit();

 private:
  std::string target_, temporary_;
  bool committed_ = false;
};

}  // namespace isopoint
