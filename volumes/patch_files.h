// Getting Bezier patches in: BPT (Holmes3D style), Newell's indexed teapot format, a RenderMan
// RIB subset (Patch "bicubic" / "bilinear" under transforms) and `synthetic-patches:` specs. The
// readers refuse hostile files as the point readers do: only regular files are opened, and every
// count is checked against the bytes present and the memory budget before anything is allocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/patches.h"

namespace isopoint {

/// What a patch input held (what `isopoint info` prints).
struct PatchFileInfo {
  std::string format;  ///< "BPT", "Newell", "RIB", "synthetic-patches"
  std::uint64_t patches = 0;
  int maxDegreeU = 0, maxDegreeV = 0;
  std::uint64_t controlPoints = 0;
  bool turnedOutward = false;      ///< orientOutward flipped the set
  std::vector<std::string> notes;  ///< e.g. "3 RIB statements skipped: Display, Color (2)", "4 vertices unreferenced"
};

/// True for .bpt and .rib (case-insensitive), `synthetic-patches:` specs, and a regular file whose
/// first line is one integer and whose next non-blank line is 16 comma-separated integers (Newell's
/// indexed format, which has no extension).
[[nodiscard]] bool isPatchInput(const std::string& input);
/// Reads a patch file or a `synthetic-patches:teapot[,split=K]` spec (split: each patch cut into
/// K x K by de Casteljau, sub-patch (a, b) of patch p at patches[(p * K + a) * K + b], a along u).
/// The set passes validatePatchSet and has had orientOutward applied. maxMemory 0 means
/// defaultMemoryBudget(). Throws VolumeError naming the input and the reason.
[[nodiscard]] PatchSet loadPatches(const std::string& input, std::uint64_t maxMemory, PatchFileInfo* info = nullptr);
/// The pure parser over bytes in memory (what the fuzzer drives): `format` is "bpt", "newell" or
/// "rib"; `name` is used in messages, and the bytes count as held against the budget.
[[nodiscard]] PatchSet parsePatches(const std::string& format, const std::uint8_t* data, std::size_t size,
                                    const std::string& name, std::uint64_t maxMemory, PatchFileInfo* info = nullptr);

}  // namespace isopoint
