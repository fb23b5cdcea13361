#include "volumes/source.h"

#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "volumes/formats.h"
#include "volumes/input_file.h"

namespace isopoint {

void ByteStream::skip(std::uint64_t n) {
  std::vector<std::uint8_t> scratch(std::size_t(std::min<std::uint64_t>(n, 1 << 20)));
  while (n > 0) {
    std::size_t step = std::size_t(std::min<std::uint64_t>(n, scratch.size()));
    read(scratch.data(), step);
    n -= step;
  }
}

namespace {

std::string sizeText(std::uint64_t n) { return std::to_string(n) + " bytes"; }

std::ifstream openInput(const std::string& path) {
  (void)requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  return in;
}

std::uint64_t fileSize(std::ifstream& in, const std::string& path) {
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0) throw VolumeError(path, "cannot read file (is it a directory?)");
  return std::uint64_t(size);
}

class FileRegion final : public ByteStream {
 public:
  FileRegion(const std::string& path, std::uint64_t offset, std::uint64_t length) : path_(path), in_(openInput(path)) {
    const std::uint64_t size = fileSize(in_, path);
    if (offset > size || size - offset < length)
      throw VolumeError(path, "truncated: the samples need " + sizeText(length) + " after its first " + sizeText(offset) +
                                  " (" + std::to_string(offset + length) + " in all), the file has " + sizeText(size));
    in_.seekg(std::streamoff(offset));
    left_ = length;
  }
  void read(std::uint8_t* out, std::size_t n) override {
    if (n > left_) throw VolumeError(path_, "truncated: read past the samples' end");
    if (n && !in_.read(reinterpret_cast<char*>(out), std::streamsize(n)))
      throw VolumeError(path_, "truncated or unreadable while reading samples");
    left_ -= n;
  }
  void skip(std::uint64_t n) override {
    if (n > left_) throw VolumeError(path_, "truncated: skip past the samples' end");
    in_.seekg(std::streamoff(n), std::ios::cur);
    left_ -= n;
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t left_ = 0;
};

class GzipRegion final : public ByteStream {
 public:
  GzipRegion(const std::string& path, std::uint64_t offset) : path_(path), in_(openInput(path)), input_(1 << 18) {
    const std::uint64_t size = fileSize(in_, path);
    if (offset > size) throw VolumeError(path, "truncated: compressed data would start past the end of the file");
    in_.seekg(std::streamoff(offset));
    if (inflateInit2(&zs_, 15 + 32) != Z_OK) throw VolumeError(path, "cannot initialise zlib");
  }
  ~GzipRegion() override { inflateEnd(&zs_); }
  void read(std::uint8_t* out, std::size_t n) override {
    zs_.next_out = out;
    while (n > 0) {
      if (ended_) throw VolumeError(path_, "truncated: the compressed (gzip/zlib) stream ends before the samples do");
      if (zs_.avail_in == 0) refill();
      const uInt step = uInt(std::min<std::size_t>(n, 1u << 30));
      zs_.avail_out = step;
      const uInt before = zs_.avail_in;
      int rc = inflate(&zs_, Z_NO_FLUSH);
      const std::size_t produced = step - zs_.avail_out;
      n -= produced;
      if (rc == Z_STREAM_END) {
        // A gzip file may hold several members one after the other (pigz, bgzip, cat a.gz b.gz):
        // go on with the next one while input remains.
        if (zs_.avail_in == 0) refill();
        if (zs_.avail_in > 0) inflateReset(&zs_);
        else ended_ = true;
      }
      else if (rc == Z_BUF_ERROR && produced == 0 && before == zs_.avail_in && eof_)
        throw VolumeError(path_, "truncated: the compressed (gzip/zlib) stream ends before the samples do");
      else if (rc != Z_OK && rc != Z_BUF_ERROR)
        throw VolumeError(path_, std::string("compressed (gzip/zlib) data is corrupt (") + (zs_.msg ? zs_.msg : "zlib error") + ")");
    }
  }

 private:
  void refill() {
    if (eof_) return;
    in_.read(reinterpret_cast<char*>(input_.data()), std::streamsize(input_.size()));
    std::streamsize got = in_.gcount();
    if (got <= 0) {
      eof_ = true;
      return;
    }
    if (std::size_t(got) < input_.size()) eof_ = true;
    zs_.next_in = input_.data();
    zs_.avail_in = uInt(got);
  }

  std::string path_;
  std::ifstream in_;
  std::vector<std::uint8_t> input_;
  z_stream zs_{};
  bool eof_ = false, ended_ = false;
};

class Memory final : public ByteStream {
 public:
  Memory(std::vector<std::uint8_t> bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}
  void read(std::uint8_t* out, std::size_t n) override {
    if (n > bytes_.size() - pos_) throw VolumeError(name_, "truncated: the data end before the samples do");
    if (n) std::memcpy(out, bytes_.data() + pos_, n);
    pos_ += n;
  }

 private:
  std::vector<std::uint8_t> bytes_;
  std::string name_;
  std::size_t pos_ = 0;
};

class Concat final : public ByteStream {
 public:
  explicit Concat(std::vector<StreamPart> parts) : parts_(std::move(parts)) {}
  void read(std::uint8_t* out, std::size_t n) override {
    while (n > 0) {
      if (current_ >= parts_.size()) throw VolumeError("data file list", "truncated: read past the last file");
      StreamPart& part = parts_[current_];
      if (!stream_) stream_ = part.open();
      const std::size_t step = std::size_t(std::min<std::uint64_t>(n, part.length));
      stream_->read(out, step);
      part.length -= step;
      out += step;
      n -= step;
      if (part.length == 0) {
        ++current_;
        stream_.reset();
      }
    }
  }

 private:
  std::vector<StreamPart> parts_;
  std::unique_ptr<ByteStream> stream_;
  std::size_t current_ = 0;
};

}  // namespace

std::unique_ptr<ByteStream> openFileRegion(const std::string& path, std::uint64_t offset, std::uint64_t length) {
  return std::make_unique<FileRegion>(path, offset, length);
}
std::unique_ptr<ByteStream> openGzipRegion(const std::string& path, std::uint64_t offset) {
  return std::make_unique<GzipRegion>(path, offset);
}
std::unique_ptr<ByteStream> openMemory(std::vector<std::uint8_t> bytes, std::string name) {
  return std::make_unique<Memory>(std::move(bytes), std::move(name));
}

// ---------------------------------------------------------------------------------------------

void SliceSource::skip() {
  std::vector<float> scratch(std::size_t(dims.x) * std::size_t(dims.y));
  read(scratch.data());
}

namespace {

class Decoding final : public SliceSource {
 public:
  Decoding(std::unique_ptr<ByteStream> bytes, glm::ivec3 d, SampleType type, bool big, double slope, double intercept)
      : bytes_(std::move(bytes)), type_(type), big_(big), slope_(slope), intercept_(intercept) {
    dims = d;
    sliceBytes_ = std::uint64_t(d.x) * std::uint64_t(d.y) * sampleSize(type);
  }
  void read(float* out) override {
    buffer_.resize(std::size_t(sliceBytes_));
    bytes_->read(buffer_.data(), buffer_.size());
    const std::size_t n = std::size_t(dims.x) * std::size_t(dims.y);
    decodeSamplesInto(buffer_.data(), n, type_, big_, out);
    if (slope_ != 1.0 || intercept_ != 0.0)
      for (std::size_t i = 0; i < n; ++i) out[i] = float(slope_ * out[i] + intercept_);
  }
  void skip() override { bytes_->skip(sliceBytes_); }

 private:
  std::unique_ptr<ByteStream> bytes_;
  SampleType type_;
  bool big_;
  double slope_, intercept_;
  std::uint64_t sliceBytes_;
  std::vector<std::uint8_t> buffer_;
};

class FromGrid final : public SliceSource {
 public:
  explicit FromGrid(std::shared_ptr<const Grid> g) : grid_(std::move(g)) { dims = grid_->dims; }
  void read(float* out) override {
    const std::size_t n = std::size_t(dims.x) * std::size_t(dims.y);
    std::memcpy(out, grid_->values.data() + std::size_t(k_++) * n, n * sizeof(float));
  }
  void skip() override { ++k_; }

 private:
  std::shared_ptr<const Grid> grid_;
  int k_ = 0;
};

}  // namespace

std::unique_ptr<SliceSource> decodingSource(std::unique_ptr<ByteStream> bytes, glm::ivec3 dims, SampleType type, bool bigEndian,
                                            double slope, double intercept) {
  return std::make_unique<Decoding>(std::move(bytes), dims, type, bigEndian, slope, intercept);
}

std::unique_ptr<SliceSource> gridSource(std::shared_ptr<const Grid> grid) { return std::make_unique<FromGrid>(std::move(grid)); }

std::unique_ptr<ByteStream> concatStreams(std::vector<StreamPart> parts) {
  return std::make_unique<Concat>(std::move(parts));
}

// ---------------------------------------------------------------------------------------------

VoxelBox cropBox(const glm::ivec3& dims, const Sampling& sampling) {
  if (!sampling.crop) return {glm::ivec3(0), dims};
  const VoxelBox& c = *sampling.crop;
  for (int a = 0; a < 3; ++a)
    if (c.lo[a] < 0 || c.hi[a] > dims[a] || c.lo[a] >= c.hi[a])
      throw std::invalid_argument("--crop " + std::to_string(c.lo.x) + "," + std::to_string(c.lo.y) + "," + std::to_string(c.lo.z) +
                                  "," + std::to_string(c.hi.x) + "," + std::to_string(c.hi.y) + "," + std::to_string(c.hi.z) +
                                  " does not lie inside the grid's " + std::to_string(dims.x) + "x" + std::to_string(dims.y) +
                                  "x" + std::to_string(dims.z) + " voxels (half-open: 0 <= x0 < x1 <= X)");
  return c;
}

glm::ivec3 sampledDims(const glm::ivec3& dims, const Sampling& sampling) {
  const VoxelBox box = cropBox(dims, sampling);
  const int n = std::max(1, sampling.downsample);
  return (box.hi - box.lo + (n - 1)) / n;
}

std::uint64_t readingBytes(const glm::ivec3& dims, const Sampling& sampling) {
  const std::uint64_t slice = std::uint64_t(dims.x) * std::uint64_t(dims.y);
  const glm::ivec3 out = sampledDims(dims, sampling);
  const std::uint64_t outSlice = std::uint64_t(out.x) * std::uint64_t(out.y);
  // a float slice plus its stored bytes (up to 8 per sample), and sums and counts per output slice
  return slice * (4 + 8) + outSlice * (8 + 4);
}

Grid assembleGrid(OpenedVolume& volume, const Sampling& sampling) {
  const VolumeHeader& h = volume.header;
  const glm::ivec3 native = h.dims;
  const VoxelBox box = cropBox(native, sampling);
  const int n = std::max(1, sampling.downsample);
  Grid g;
  if (volume.prototype) {  // keep truth and nominal range; the values come from the slices
    g.truth = volume.prototype->truth;
    g.nominalMin = volume.prototype->nominalMin;
    g.nominalMax = volume.prototype->nominalMax;
  }
  g.dims = sampledDims(native, sampling);
  g.spacing = h.spacing * double(n);
  g.directions = h.directions;
  g.space = h.space;
  // The centre of the first block, in world coordinates along the (possibly rotated) axes.
  g.origin = h.origin + h.directions * ((glm::dvec3(box.lo) + 0.5 * double(n - 1)) * h.spacing);
  g.suggestedIso = h.suggestedIso;
  g.values.assign(g.voxelCount(), 0.0f);

  const std::size_t sliceCount = std::size_t(native.x) * std::size_t(native.y);
  const std::size_t outSlice = std::size_t(g.dims.x) * std::size_t(g.dims.y);
  std::vector<float> slice(sliceCount);
  std::vector<double> sum(outSlice);
  std::vector<std::uint32_t> count(outSlice);
  SliceSource& src = *volume.slices;
  for (int k = 0; k < box.hi.z; ++k) {
    if (k < box.lo.z) {
      src.skip();
      continue;
    }
    src.read(slice.data());
    const int ok = (k - box.lo.z) / n;
    for (int j = box.lo.y; j < box.hi.y; ++j) {
      const float* row = slice.data() + std::size_t(j) * std::size_t(native.x);
      const std::size_t outRow = std::size_t((j - box.lo.y) / n) * std::size_t(g.dims.x);
      for (int i = box.lo.x; i < box.hi.x; ++i) {
        const float v = row[i];
        const std::size_t o = outRow + std::size_t((i - box.lo.x) / n);
        if (!std::isfinite(v)) {
          if (n == 1) sum[o] = v, count[o] = 1;  // kept as it is; prepareVolume replaces it and says so
          continue;
        }
        sum[o] += v;
        ++count[o];
      }
    }
    const bool lastOfBlock = (k - box.lo.z) % n == n - 1 || k == box.hi.z - 1;
    if (!lastOfBlock) continue;
    float* out = g.values.data() + std::size_t(ok) * outSlice;
    for (std::size_t o = 0; o < outSlice; ++o) {
      out[o] = count[o] ? float(sum[o] / count[o]) : NAN;
      sum[o] = 0.0;
      count[o] = 0;
    }
  }
  if (!volume.prototype) {
    auto [lo, hi] = finiteRange(g.values);
    g.nominalMin = lo;
    g.nominalMax = hi;
  }
  return g;
}

// ---------------------------------------------------------------------------------------------

namespace {

// Offset just past `lines` newlines from `offset` (NRRD "line skip").
std::uint64_t skipLines(const std::string& path, std::uint64_t offset, std::int64_t lines) {
  if (lines <= 0) return offset;
  std::ifstream in = openInput(path);
  in.seekg(std::streamoff(offset));
  std::vector<char> buf(1 << 16);
  std::uint64_t pos = offset;
  while (lines > 0) {
    in.read(buf.data(), std::streamsize(buf.size()));
    const std::streamsize got = in.gcount();
    if (got <= 0) throw VolumeError(path, "truncated: the line skip runs past the end of the file");
    for (std::streamsize i = 0; i < got && lines > 0; ++i, ++pos)
      if (buf[std::size_t(i)] == '\n') --lines;
  }
  return pos;
}

std::unique_ptr<ByteStream> openPart(const DataPart& part) {
  std::uint64_t offset = skipLines(part.path, part.offset, part.lineSkip);
  if (part.gzip) {
    std::unique_ptr<ByteStream> s = openGzipRegion(part.path, offset);
    if (part.skipDecoded) s->skip(part.skipDecoded);
    return s;
  }
  if (part.fromEnd) {
    std::ifstream in = openInput(part.path);
    const std::uint64_t size = fileSize(in, part.path);
    if (size < part.length)
      throw VolumeError(part.path, "truncated: the samples need " + sizeText(part.length) + ", the file has " + sizeText(size));
    offset = size - part.length;
  } else {
    if (__builtin_add_overflow(offset, part.skipDecoded, &offset)) throw VolumeError(part.path, "byte skip overflows");
  }
  return openFileRegion(part.path, offset, part.length);
}

// Deflate inflates at most 1032 bytes from each compressed byte (a 258-byte match in 2 bits).
constexpr std::uint64_t kMaxInflateRatio = 1032;

// Every part is a regular file holding the bytes its header claims, checked before a sample is
// read or the grid allocated: a list's later files would otherwise be found missing, blocking or
// short only after the grid was allocated.
void checkParts(const std::vector<DataPart>& parts) {
  for (const DataPart& part : parts) {
    const std::uint64_t size = requireRegularFile(part.path, part.owner, part.role);
    if (part.gzip) {
      const std::uint64_t compressed = size > part.offset ? size - part.offset : 0;
      const double most = double(compressed) * double(kMaxInflateRatio) + 1024.0;
      const double need = double(part.length) + double(part.skipDecoded);
      if (need > most)
        throw VolumeError(part.path, "the compressed stream holds " + sizeText(compressed) + ", from which at most " +
                                         formatBytes(most) + " can inflate, but the header needs " + formatBytes(need) +
                                         " (a lying header or a truncated file)");
    } else if (part.lineSkip <= 0 && !part.fromEnd) {
      std::uint64_t end = 0;
      if (__builtin_add_overflow(part.offset, part.skipDecoded, &end) || __builtin_add_overflow(end, part.length, &end) ||
          end > size)
        throw VolumeError(part.path, "truncated: the samples need " + sizeText(part.length) + " after its first " +
                                         sizeText(part.offset + part.skipDecoded) + " (" +
                                         std::to_string(part.offset + part.skipDecoded + part.length) + " in all), the file has " +
                                         sizeText(size));
    } else if (part.length > size) {
      throw VolumeError(part.path, "truncated: the samples need " + sizeText(part.length) + ", the file has " + sizeText(size));
    }
  }
}

}  // namespace

OpenedVolume openParsed(ParsedHeader parsed) {
  checkParts(parsed.parts);
  OpenedVolume v;
  std::unique_ptr<ByteStream> bytes;
  if (parsed.parts.size() == 1) {
    bytes = openPart(parsed.parts[0]);
  } else {
    std::vector<StreamPart> parts;
    for (const DataPart& p : parsed.parts) parts.push_back({[p] { return openPart(p); }, p.length});
    bytes = concatStreams(std::move(parts));
  }
  v.slices = decodingSource(std::move(bytes), parsed.header.dims, parsed.type, parsed.bigEndian, parsed.header.slope,
                            parsed.header.intercept);
  v.header = std::move(parsed.header);
  return v;
}

}  // namespace isopoint
