// libFuzzer target: VDB files through the whole reader, as `isopoint convert` reads them: the
// framing check in this process, then OpenVDB (metadata, tree, dense slices) in the worker process
// (volumes/isolated_reader.h). OpenVDB reads files, so each input is written to one temporary file.
// A crash, an abort or a limit in the worker must come back as a VolumeError naming the file;
// anything else, or any failure of this process, is a finding. (The worker's coverage stays in the
// worker: libFuzzer is guided by this process's code, the framing check and the protocol.)
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "volumes/load.h"

namespace {

std::string makeInputFile() {
  char name[] = "/tmp/isopoint_fuzz_vdb_XXXXXX.vdb";
  const int fd = mkstemps(name, 4);
  if (fd < 0) std::abort();
  close(fd);
  return name;
}

// One file per fuzzing process, rewritten for each input and removed at exit.
const std::string& inputPath() {
  static const std::string path = makeInputFile();
  static const int removed = std::atexit([] { unlink(path.c_str()); });
  (void)removed;
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = inputPath();
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  isopoint::LoadOptions options;
  options.maxMemory = std::uint64_t(256) << 20;
  try {
    const isopoint::Grid g = isopoint::loadVolume(path, options);
    if (g.dims.x < 1 || g.dims.y < 1 || g.dims.z < 1 || g.values.size() != g.voxelCount()) __builtin_trap();
  } catch (const isopoint::VolumeError& e) {
    if (std::string(e.what()).rfind(path + ": ", 0) != 0) __builtin_trap();  // every refusal names the file
  }
  return 0;
}
