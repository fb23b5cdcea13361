#include "volumes/input_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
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

}  // namespace isopoint
