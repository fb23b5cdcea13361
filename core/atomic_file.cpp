#include "core/atomic_file.h"

#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace isopoint {

namespace fs = std::filesystem;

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
  fs::rename(temporary, path, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw std::runtime_error(path + ": cannot write file (" + ec.message() + ")");
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  PendingFile file(path);
  {
    std::ofstream out(file.path(), std::ios::binary);
    if (!out || !out.write(bytes.data(), std::streamsize(bytes.size())) || !out.flush())
      throw std::runtime_error(path + ": cannot write file");
  }
  file.commit();
}

PendingFile::PendingFile(std::string target) : target_(std::move(target)), temporary_(temporarySiblingPath(target_)) {}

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
