// Getting grids in: one entry point for every input isopoint reads.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

/// A file or spec could not be read; what() names the input and the reason.
class VolumeError : public std::runtime_error {
 public:
  VolumeError(const std::string& input, const std::string& reason) : std::runtime_error(input + ": " + reason) {}
};

/// How to read inputs that carry no header (raw) or hold several grids (VDB).
struct LoadOptions {
  std::optional<glm::ivec3> dims;          ///< raw: X,Y,Z
  std::string type;                        ///< raw: u8 | u16 | i16 | f32
  std::string endian = "little";           ///< raw: little | big
  std::optional<glm::dvec3> spacing;       ///< raw: mm (overrides a header's spacing elsewhere)
  std::string gridName;                    ///< vdb: grid to read (default: the first FloatGrid)
};

/// Reads `input`: `synthetic:NAME[,k=v...]`, a `.nrrd`/`.nhdr`, a NIfTI-1 `.nii`/`.nii.gz`/`.hdr`,
/// a `.vdb`, or a raw file (which
/// needs dims and type). Throws VolumeError naming the input and the reason.
[[nodiscard]] Grid loadVolume(const std::string& input, const LoadOptions& options);

// Format readers, each throwing VolumeError.
[[nodiscard]] Grid readRaw(const std::string& path, const LoadOptions& options);
[[nodiscard]] Grid readNrrd(const std::string& path);
/// NIfTI-1: .nii, .nii.gz, or a .hdr (+ .img or .img.gz) pair; either byte order.
[[nodiscard]] Grid readNifti(const std::string& path);
/// MetaImage: .mha (LOCAL data) or .mhd with its data file; raw or zlib-compressed.
[[nodiscard]] Grid readMetaImage(const std::string& path);
[[nodiscard]] Grid readVdb(const std::string& path, const std::string& gridName);
[[nodiscard]] Grid makeSynthetic(const std::string& spec);

/// Sample types the readers decode.
enum class SampleType { I8, U8, I16, U16, I32, U32, F32, F64 };
[[nodiscard]] std::size_t sampleSize(SampleType type);
/// Decodes `count` samples of `type` from bytes in the given byte order into floats.
[[nodiscard]] std::vector<float> decodeSamples(const std::uint8_t* bytes, std::size_t count, SampleType type,
                                               bool bigEndian);
/// Reads a whole file; throws VolumeError if it cannot be opened or read.
[[nodiscard]] std::vector<std::uint8_t> readFileBytes(const std::string& path);
/// Decompresses a gzip (or zlib) stream; throws VolumeError naming `input` on corrupt data.
[[nodiscard]] std::vector<std::uint8_t> gunzip(const std::vector<std::uint8_t>& data, const std::string& input);

}  // namespace isopoint
