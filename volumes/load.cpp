#include <filesystem>

#include "volumes/load.h"

namespace isopoint {

namespace {
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                                                 [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}
}  // namespace

Grid loadVolume(const std::string& input, const LoadOptions& options) {
  Grid g;
  try {
    if (input.rfind("synthetic:", 0) == 0) {
      g = makeSynthetic(input);
    } else {
      std::error_code ec;
      if (!std::filesystem::exists(input, ec)) throw VolumeError(input, "no such file");
      if (std::filesystem::is_directory(input, ec)) throw VolumeError(input, "is a directory, not a volume file");
      if (endsWith(input, ".nrrd") || endsWith(input, ".nhdr")) g = readNrrd(input);
      else if (endsWith(input, ".nii") || endsWith(input, ".nii.gz") || endsWith(input, ".hdr")) g = readNifti(input);
      else if (endsWith(input, ".mha") || endsWith(input, ".mhd")) g = readMetaImage(input);
      else if (endsWith(input, ".vdb")) g = readVdb(input, options.gridName);
      else g = readRaw(input, options);
    }
    if (options.spacing && input.rfind("synthetic:", 0) != 0) g.spacing = *options.spacing;
    validateGrid(g);
  } catch (const VolumeError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw VolumeError(input, "not enough memory for this volume");
  } catch (const std::exception& e) {
    throw VolumeError(input, e.what());
  }
  return g;
}

}  // namespace isopoint
