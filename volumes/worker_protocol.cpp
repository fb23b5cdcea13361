#include "volumes/worker_protocol.h"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>

namespace isopoint::worker {

namespace {

void packVec(Packer& p, const glm::dvec3& v) {
  for (int a = 0; a < 3; ++a) p.f64(v[a]);
}
glm::dvec3 unpackVec(Unpacker& u) {
  glm::dvec3 v;
  for (int a = 0; a < 3; ++a) v[a] = u.f64();
  return v;
}

}  // namespace

std::string packHeader(const IsolatedHeader& ih) {
  const VolumeHeader& h = ih.header;
  Packer p;
  p.str(h.format);
  for (int a = 0; a < 3; ++a) p.i32(h.dims[a]);
  p.str(h.sampleType);
  p.str(h.encoding);
  packVec(p, h.spacing);
  packVec(p, h.origin);
  for (int c = 0; c < 3; ++c) packVec(p, h.directions[c]);
  p.str(h.space);
  p.str(h.orientationSource);
  p.f64(h.slope);
  p.f64(h.intercept);
  p.u8(h.suggestedIso ? 1 : 0);
  p.f64(h.suggestedIso.value_or(0.0));
  p.u64(h.notes.size());
  for (const std::string& n : h.notes) p.str(n);
  p.u64(h.readerBytes);
  p.u64(ih.sampleBytes);
  p.f64(ih.sampleCpuSeconds);
  return p.bytes();
}

IsolatedHeader unpackHeader(const std::string& bytes) {
  Unpacker u(bytes);
  IsolatedHeader ih;
  VolumeHeader& h = ih.header;
  h.format = u.str();
  for (int a = 0; a < 3; ++a) h.dims[a] = u.i32();
  h.sampleType = u.str();
  h.encoding = u.str();
  h.spacing = unpackVec(u);
  h.origin = unpackVec(u);
  for (int c = 0; c < 3; ++c) h.directions[c] = unpackVec(u);
  h.space = u.str();
  h.orientationSource = u.str();
  h.slope = u.f64();
  h.intercept = u.f64();
  const bool hasIso = u.u8() != 0;
  const double iso = u.f64();
  if (hasIso) h.suggestedIso = iso;
  const std::uint64_t notes = u.u64();
  if (notes > bytes.size()) throw std::runtime_error("more notes than bytes");
  for (std::uint64_t i = 0; i < notes; ++i) h.notes.push_back(u.str());
  h.readerBytes = u.u64();
  ih.sampleBytes = u.u64();
  ih.sampleCpuSeconds = u.f64();
  if (!u.done()) throw std::runtime_error("bytes after the header");
  if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1) throw std::runtime_error("dims that are not positive");
  return ih;
}

bool sendAll(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= std::size_t(w);
  }
  return true;
}

bool receiveAll(int fd, void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= std::size_t(r);
  }
  return true;
}

}  // namespace isopoint::worker
