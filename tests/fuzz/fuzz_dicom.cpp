// libFuzzer target: a DICOM file as the one slice of a series folder, through the whole reader:
// the folder listing in this process, then GDCM (the header scan, the series, the pixels) in the
// worker process (volumes/isolated_reader.h). Each input is written to one temporary folder. A
// crash, an assertion or a limit in the worker must come back as a VolumeError naming the folder;
// anything else, or any failure of this process, is a finding. (The worker's coverage stays in the
// worker: libFuzzer is guided by this process's code, the listing and the protocol.)
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "volumes/load.h"

namespace {

std::string makeFolder() {
  char name[] = "/tmp/isopoint_fuzz_dicom_XXXXXX";
  if (!mkdtemp(name)) std::abort();
  return name;
}

// One folder per fuzzing process, its one slice rewritten for each input; removed at exit.
const std::string& folder() {
  static const std::string path = makeFolder();
  static const int removed = std::atexit([] {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  });
  (void)removed;
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& dir = folder();
  std::ofstream(dir + "/slice.dcm", std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  isopoint::LoadOptions options;
  options.maxMemory = std::uint64_t(256) << 20;
  try {
    const isopoint::Grid g = isopoint::loadVolume(dir, options);
    if (g.dims.z != 1 || g.dims.x < 1 || g.dims.y < 1 || g.values.size() != g.voxelCount()) __builtin_trap();
  } catch (const isopoint::VolumeError& e) {
    if (std::string(e.what()).rfind(dir, 0) != 0) __builtin_trap();  // every refusal names the folder (or its file)
  }
  return 0;
}
