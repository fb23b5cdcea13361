#include <zlib.h>

#include "volumes/load.h"

namespace isopoint {

std::vector<std::uint8_t> gunzip(const std::vector<std::uint8_t>& data, const std::string& input, std::size_t limit) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw VolumeError(input, "cannot initialise zlib");
  std::vector<std::uint8_t> out;
  // Grow by doubling, never past `limit`: a hostile stream cannot make us inflate more than asked.
  out.resize(std::min(limit, std::max<std::size_t>(data.size() * 4, 1 << 16)));
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = uInt(data.size());
  int rc = Z_OK;
  while (rc != Z_STREAM_END && zs.total_out < limit) {
    if (zs.total_out >= out.size()) out.resize(std::min(limit, out.size() * 2));
    zs.next_out = out.data() + zs.total_out;
    zs.avail_out = uInt(out.size() - zs.total_out);
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) break;
    if (rc != Z_OK && !(rc == Z_BUF_ERROR && zs.avail_in == 0)) {
      inflateEnd(&zs);
      throw VolumeError(input, std::string("gzip data is corrupt (") + (zs.msg ? zs.msg : "zlib error") + ")");
    }
    if (zs.avail_in == 0 && zs.avail_out != 0) {
      if (limit != std::size_t(-1)) break;  // a prefix was asked for: the caller checks its size
      inflateEnd(&zs);
      throw VolumeError(input, "gzip data is truncated");
    }
  }
  out.resize(zs.total_out);
  inflateEnd(&zs);
  return out;
}

}  // namespace isopoint
