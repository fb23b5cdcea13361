// The `.slim` file: a SLIM model (core/slim.h) in a versioned little-endian binary layout,
// specified in share/slim_format.md. The reader refuses hostile files the way the volume and
// point readers do (README "Volumes", hostile input): the surfel count is checked against the
// bytes present and the memory budget before anything is allocated, only regular files are
// opened, and a model comes back only when every number is finite, every frame orthonormal and
// every parent and child link consistent.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/slim.h"

namespace isopoint {

/// The version this build writes and the only one it reads.
constexpr std::uint32_t kSlimFormatVersion = 2;  ///< written; version 1 (no cover flags) is read too
/// Bytes before the first surfel record (the fixed header of version 1).
constexpr std::size_t kSlimHeaderBytes = 48;
/// Bytes of the CRC-32 that ends the file.
constexpr std::size_t kSlimChecksumBytes = 4;
/// Bytes of one surfel record of a model of `degree` (1, 2 or 3): 128 + 8 per coefficient.
[[nodiscard]] constexpr std::size_t slimRecordBytes(int degree) { return 128 + 8 * std::size_t(slimCoefficientCount(degree)); }

/// What a `.slim` file holds, in brief (what `isopoint info` prints).
struct SlimFileInfo {
  std::uint32_t version = 0;
  int degree = 0;
  std::uint64_t surfels = 0;
  std::uint64_t leaves = 0;
  int levels = 0;       ///< distinct surfel levels
  double tErr = 0.0;    ///< T_err of the finest level (mm)
  double alpha = 0.0;
  std::int32_t root = -1;
};

/// The file's bytes for `model`; throws std::invalid_argument when the model is one a reader
/// would refuse (so no file is ever written that cannot be read back).
[[nodiscard]] std::string encodeSlim(const SlimModel& model);
/// Writes `model` to `path` through a temporary sibling: a failure leaves no file (and an
/// existing one untouched). Throws std::runtime_error or std::invalid_argument naming `path`.
void writeSlim(const SlimModel& model, const std::string& path);
/// The pure parser over bytes in memory (what the fuzzer drives); `name` is used in messages.
/// `maxMemory` bounds the bytes held plus the model made (0: defaultMemoryBudget()). Throws
/// VolumeError naming `name` and the reason.
[[nodiscard]] SlimModel parseSlim(const std::uint8_t* data, std::size_t size, const std::string& name,
                                  std::uint64_t maxMemory);
/// Reads a `.slim` file: a regular file whose header is checked against its size and the budget
/// before the rest is read. Throws VolumeError naming `path` and the reason.
[[nodiscard]] SlimModel loadSlim(const std::string& path, std::uint64_t maxMemory);
/// Reads and checks a `.slim` file and sums it up. Throws VolumeError as loadSlim does.
[[nodiscard]] SlimFileInfo inspectSlim(const std::string& path, std::uint64_t maxMemory);
/// True when `path` ends in .slim (case-insensitive) or is a regular file starting with the magic.
[[nodiscard]] bool isSlimInput(const std::string& path);

}  // namespace isopoint
