// isopoint-reader: the worker process of the readers that trust their input (OpenVDB's, GDCM's;
// volumes/isolated_reader.h). isopoint starts it with its socket at descriptor 3 and reads the
// volume's header and slices from it; it is no command for users.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "volumes/reader_worker.h"

int main(int argc, char** argv) {
  char* end = nullptr;
  const long parent = argc == 3 && std::strcmp(argv[1], "--worker") == 0 ? std::strtol(argv[2], &end, 10) : 0;
  if (parent <= 0 || !end || *end != '\0') {
    std::fprintf(stderr, "isopoint-reader: isopoint's reader worker, started by isopoint only (isopoint-reader --worker PARENT_PID)\n");
    return 2;
  }
  isopoint::worker::runReaderProgram(3, pid_t(parent));
}
