// The header parsers of the text and fixed-struct formats, as pure functions of the header bytes
// (no file is opened), so fuzz targets and tests can drive them directly. Each returns the header
// and where the sample bytes lie; `open*` in load.h then streams them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volumes/load.h"

namespace isopoint {

/// Where a run of sample bytes lies.
struct DataPart {
  std::string path;            ///< file holding them
  std::uint64_t offset = 0;    ///< bytes of the file before them (before decompression)
  std::int64_t lineSkip = 0;   ///< NRRD: text lines to pass over first
  bool gzip = false;           ///< gzip or zlib stream from offset
  std::uint64_t skipDecoded = 0;  ///< bytes to pass over after decompression (NRRD byte skip, .nii.gz vox_offset)
  bool fromEnd = false;        ///< raw data at the end of the file (NRRD byte skip -1, MetaImage HeaderSize -1)
  std::uint64_t length = 0;    ///< sample bytes this part holds
  std::string owner;           ///< the header naming this file, when it is another file
  std::string role;            ///< what the file is to the owner ("its data file 'x.raw'", as written)
};

/// A parsed header: geometry, sample layout and the parts that hold the samples, in order.
struct ParsedHeader {
  VolumeHeader header;
  SampleType type = SampleType::U8;
  bool bigEndian = false;
  std::vector<DataPart> parts;
  /// Total sample bytes: dims product times sample size, checked against overflow.
  std::uint64_t sampleBytes = 0;
};

/// NRRD: `bytes` is the start of `path` (at least the whole header). Data files are resolved
/// against path's folder.
[[nodiscard]] ParsedHeader parseNrrdHeader(const std::string& path, const std::uint8_t* bytes, std::size_t size);
/// MetaImage: `bytes` is the start of `path`; `fileSize` its full size (LOCAL data follow the header).
[[nodiscard]] ParsedHeader parseMetaImageHeader(const std::string& path, const std::uint8_t* bytes, std::size_t size);
/// NIfTI-1/2: `bytes` is the (decompressed) header; `dataPath` the file holding the samples and
/// `gzip` whether that file is compressed.
[[nodiscard]] ParsedHeader parseNiftiHeader(const std::string& path, const std::uint8_t* bytes, std::size_t size,
                                            const std::string& dataPath, bool gzip);

/// dims product times sample size, or a VolumeError when it overflows 64 bits or is zero.
[[nodiscard]] std::uint64_t checkedSampleBytes(const std::string& path, std::uint64_t x, std::uint64_t y, std::uint64_t z,
                                               std::size_t sampleBytes);
/// The slices of a parsed header, read from its parts.
[[nodiscard]] OpenedVolume openParsed(ParsedHeader parsed);
/// Axis letters of the directions in RAS space ("RAS", "LPI", ...; "oblique" when an axis is
/// more than ~1 degree off a patient axis; "" without a space).
[[nodiscard]] std::string orientationCode(const glm::dmat3& directions, const std::string& space);
/// Names and sizes of a raw --type: u8 i8 u16 i16 u32 i32 f32 f64.
[[nodiscard]] SampleType parseRawType(const std::string& path, const std::string& type);

}  // namespace isopoint
