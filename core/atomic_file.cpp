#include "core/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace isopoint {

namespace fs = std::filesystem;

void requireWritableTarget(const std::string& path) {
  const fs::path target(path);
  std::error_code ec;
  if (path.empty()) throw std::runtime_error("an output needs a file name");
  if (fs::is_directory(target, ec)) throw std::runtime_error(path + ": is a directory; give a file name");
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(path + ": cannot create its folder " + dir.string() + " (" + ec.message() + ")");
  }
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(path + ": " + dir.string() + " is not a folder");
  if (access(dir.c_str(), W_OK) != 0)
    throw std::runtime_error(path + ": its folder " + dir.string() + " is not writable (" + std::strerror(errno) + ")");
}

std::string temporarySiblingPath(const std::string& path) {
  const fs::path target(path);
  std::random_device rd;
  fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  // ".nii.gz" keeps both suffixes, so writers that look at the extension see the target's.
  std::string name = target.filename().string();
  std::size_t dot = name.find('.', 1);
  std::string stem = dot == std::string::npos ? name : name.substr(0, dot);
  std::string ext = dot == std::string::npos ? std::string() : name.substr(dot);
  return (dir / ("." + stem + ".tmp" + std::to_string(rd() % 1000000) + ext)).string();
}

void commitTemporary(const std::string& temporary, const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    fs::remove(temporary, ec);
    throw std::runtime_error(path + ": is a directory; give a file name");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    fs::remove(temporary, ec);
    throw std::runtime_error(path + ": cannot write file (" + std::strerror(error) + ")");
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  PendingFile file(path);
  {
    std::ofstream out(file.path(), std::ios::binary);
    if (!out || !out.write(bytes.data(), std::streamsize(bytes.size())) || !out.flush())
      throw std::runtime_error(path + ": cannot write file (" + std::strerror(errno) + ")");
  }
  file.commit();
}

PendingFile::PendingFile(std::string target) : target_(std::move(target)) {
  requireWritableTarget(target_);
  temporary_ = temporarySiblingPath(target_);
}

PendingFile::~PendingFile() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(temporary_, ec);
}

void PendingFile::commit() {
  commitTemporary(temporary_, target_);
  committed_ = true;
}

}  // namespace isopoint
