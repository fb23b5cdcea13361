#include "volumes/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstring>

#include "volumes/load.h"

namespace isopoint {

namespace {

std::string whatItIs(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string openFailure(int error) {
  if (error == ENOENT) return "no such file";
  if (error == ELOOP) return "a loop of symbolic links";
  if (error == EACCES) return "permission denied";
  if (error == ENOTDIR) return "a component of the path is not a folder";
  return std::strerror(error);
}

}  // namespace

std::uint64_t requireRegularFile(const std::string& path, const std::string& input, const std::string& role) {
  const std::string subject = input.empty() ? path : input;
  const std::string prefix = role.empty() ? "" : role + " (" + path + "): ";
  struct stat st{};
  if (stat(path.c_str(), &st) != 0) throw VolumeError(subject, prefix + openFailure(errno));
  if (!S_ISREG(st.st_mode)) {
    const std::string kind = whatItIs(st.st_mode);
    throw VolumeError(subject, prefix + (kind == "not a regular file" ? kind : kind + ", not a regular file"));
  }
  if (access(path.c_str(), R_OK) != 0) throw VolumeError(subject, prefix + openFailure(errno));
  return std::uint64_t(st.st_size);
}

RegularFile::RegularFile(const std::string& path) : path_(path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw VolumeError(path, errno == ENOENT ? std::string("no such file") : std::string("cannot open file (") + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) {
    const std::string kind = whatItIs(st.st_mode);
    throw VolumeError(path, "not a regular file (" + (kind == "not a regular file" ? std::string("not a plain file") : kind) + ")");
  }
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw VolumeError(path, "not a regular file (it changed while being opened)");
  }
  size_ = std::uint64_t(st.st_size);
}

RegularFile::~RegularFile() { ::close(fd_); }

std::vector<std::uint8_t> RegularFile::readPrefix(std::size_t limit) const {
  std::vector<std::uint8_t> bytes(std::size_t(std::min<std::uint64_t>(size_, limit)));
  bytes.resize(readAt(0, bytes.data(), bytes.size()));
  return bytes;
}

std::vector<std::uint8_t> RegularFile::readAll() const {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size_));
  if (readAt(0, bytes.data(), bytes.size()) != bytes.size()) throw VolumeError(path_, "truncated: the file shrank while it was read");
  return bytes;
}

void RegularFile::forEachChunk(std::size_t chunk, const std::function<void(const std::uint8_t*, std::size_t)>& consume) const {
  std::vector<std::uint8_t> buffer(chunk);
  for (std::uint64_t offset = 0; offset < size_;) {
    const std::size_t got = readAt(offset, buffer.data(), std::size_t(std::min<std::uint64_t>(chunk, size_ - offset)));
    if (got == 0) return;
    consume(buffer.data(), got);
    offset += got;
  }
}

std::size_t RegularFile::readAt(std::uint64_t offset, std::uint8_t* out, std::size_t n) const {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd_, out + done, n - done, off_t(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw VolumeError(path_, std::string("cannot read file (") + std::strerror(errno) + ")");
    if (got == 0) break;
    done += std::size_t(got);
  }
  return done;
}

}  // namespace isopoint
