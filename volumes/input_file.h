// The one check every input file passes before anything opens it: a regular file, readable. A
// FIFO would block the reader forever, a device like /dev/zero never ends, a directory has no
// bytes; each is refused with what it is.
#pragma once

#include <cstdint>
#include <string>

namespace isopoint {

/// Throws VolumeError(`input`, reason) unless `path` is a readable regular file (following
/// symbolic links: a loop of them is named as such). `role`, when not empty, says what the file
/// is to the input ("data file 'tooth.raw'"), and the message names both. Returns its size.
std::uint64_t requireRegularFile(const std::string& path, const std::string& input = "", const std::string& role = "");

}  // namespace isopoint
