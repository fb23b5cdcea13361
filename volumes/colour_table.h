// Label colour tables: the FreeSurfer LUT / 3D Slicer colour table text format, one label a line:
// "index name R G B [A]" with R, G, B (and A, ignored) integers 0..255; '#' starts a comment.
#pragma once

#include <string>

#include "core/colour_maps.h"

namespace isopoint {

/// At most this many rows (FreeSurferColorLUT.txt has about 1 300).
inline constexpr std::size_t kMaxColourTableRows = 1u << 20;
/// Labels lie in [0, kMaxLabel].
inline constexpr std::int64_t kMaxLabel = (std::int64_t(1) << 31) - 1;

/// Parses a table's text; throws VolumeError(source, "line N: reason") on a malformed row, a
/// repeated label, a colour outside 0..255 or too many rows.
[[nodiscard]] LabelPalette parseColourTable(const std::string& text, const std::string& source);

/// Reads and parses a table file (a regular file of at most 64 MiB).
[[nodiscard]] LabelPalette loadColourTable(const std::string& path);

}  // namespace isopoint
