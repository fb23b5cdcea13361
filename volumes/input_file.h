// The one check every input file passes before anything opens it: a regular file, readable. A
// FIFO would block the reader forever, a device like /dev/zero never ends, a directory has no
// bytes; each is refused with what it is.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace isopoint {

/// Throws VolumeError(`input`, reason) unless `path` is a readable regular file (following
/// symbolic links: a loop of them is named as such). `role`, when not empty, says what the file
/// is to the input ("data file 'tooth.raw'"), and the message names both. Returns its size.
std::uint64_t requireRegularFile(const std::string& path, const std::string& input = "", const std::string& role = "");

/// A regular file, opened with O_NONBLOCK: directories, FIFOs, devices and sockets are refused
/// before opening (by stat) and again after it (by fstat, in case the path changed meanwhile), so
/// neither open() nor read() can wait for a writer or read forever from /dev/zero. Messages name
/// the path and what it is ("not a regular file (a FIFO)").
class RegularFile {
 public:
  explicit RegularFile(const std::string& path);
  ~RegularFile();
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;

  [[nodiscard]] std::uint64_t size() const { return size_; }
  /// The first min(size, limit) bytes (fewer if the file shrank).
  [[nodiscard]] std::vector<std::uint8_t> readPrefix(std::size_t limit) const;
  /// The whole file (whose size the caller has checked against the budget).
  [[nodiscard]] std::vector<std::uint8_t> readAll() const;
  /// Hands the file, as large as it was when opened (one that grows meanwhile is not followed),
  /// to `consume` in pieces of at most `chunk` bytes.
  void forEachChunk(std::size_t chunk, const std::function<void(const std::uint8_t*, std::size_t)>& consume) const;

 private:
  /// Up to n bytes from `offset`; fewer only at the end of the file.
  std::size_t readAt(std::uint64_t offset, std::uint8_t* out, std::size_t n) const;
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace isopoint
