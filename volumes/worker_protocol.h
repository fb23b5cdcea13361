// The messages between isopoint and a reader's worker process (volumes/isolated_reader.h), and
// the byte-level helpers both ends use. Internal to volumes/.
//
// One AF_UNIX stream socket pair joins parent and worker (a socket rather than two pipes so the
// parent can send with MSG_NOSIGNAL: a dead worker is an error code, never a SIGPIPE in isopoint).
//   worker -> parent, frames {u32 type, u32 0, u64 length} + payload:
//     Reading{file}                   the file the reader works on now (progress; failures name it)
//     Limits{bytes, kind, cpu s}      the allowance now in force (what a failure message quotes)
//     Header{IsolatedHeader}          end of the header phase; the worker then waits
//     Slice{dims.x * dims.y floats}   the slice asked for
//     Error{text}                     the reader's exception, verbatim; the worker exits
//     OutOfMemory{}                   an allocation failed under the allowance; the worker exits
//   parent -> worker: Read{i32 k}, one per slice. The first is the go-ahead: the parent has
//   checked the memory budget on the header, and only now does the worker read samples. The
//   parent closing its end means "done": the worker exits.
// A pipe carries the worker's stdout and stderr; the parent keeps its tail for the message when
// the worker dies (an assertion's text). The worker never writes to isopoint's own streams.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "volumes/isolated_reader.h"

namespace isopoint::worker {

/// Worker -> parent messages (parent -> worker is one i32 slice index per request).
enum class Message : std::uint32_t { Reading = 1, Limits, Header, Slice, Error, OutOfMemory };

/// What an address-space allowance was derived from, for the message when it is exceeded.
enum class Allowance : std::uint8_t { Header, Samples, Budget };

/// Starts every worker -> parent message; `length` payload bytes follow.
struct Frame {
  std::uint32_t type = 0;
  std::uint32_t reserved = 0;
  std::uint64_t length = 0;
};

/// A header, a file name or an error text; anything longer is a malformed message.
constexpr std::uint64_t kMaxControlMessage = 1 << 20;

/// A payload being written: values in host byte order (both ends are the same program).
class Packer {
 public:
  void u8(std::uint8_t v) { raw(&v, 1); }
  void i32(std::int32_t v) { raw(&v, 4); }
  void u64(std::uint64_t v) { raw(&v, 8); }
  void f64(double v) { raw(&v, 8); }
  void str(const std::string& s) {
    u64(s.size());
    bytes_.append(s);
  }
  [[nodiscard]] const std::string& bytes() const { return bytes_; }

 private:
  void raw(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

/// A payload being read; throws std::runtime_error past its end.
class Unpacker {
 public:
  explicit Unpacker(const std::string& bytes) : bytes_(bytes) {}
  std::uint8_t u8() { std::uint8_t v; raw(&v, 1); return v; }
  std::int32_t i32() { std::int32_t v; raw(&v, 4); return v; }
  std::uint64_t u64() { std::uint64_t v; raw(&v, 8); return v; }
  double f64() { double v; raw(&v, 8); return v; }
  std::string str() {
    const std::uint64_t n = u64();
    if (n > bytes_.size() - pos_) throw std::runtime_error("a string runs past the message");
    std::string s = bytes_.substr(pos_, std::size_t(n));
    pos_ += std::size_t(n);
    return s;
  }
  [[nodiscard]] bool done() const { return pos_ == bytes_.size(); }

 private:
  void raw(void* p, std::size_t n) {
    if (n > bytes_.size() - pos_) throw std::runtime_error("the message is too short");
    std::memcpy(p, bytes_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& bytes_;
  std::size_t pos_ = 0;
};

[[nodiscard]] std::string packHeader(const IsolatedHeader& header);
/// Throws std::runtime_error on a malformed payload or dims that are not positive.
[[nodiscard]] IsolatedHeader unpackHeader(const std::string& bytes);

/// Sends all n bytes (MSG_NOSIGNAL: a closed peer is an error code, not a SIGPIPE); false when
/// the peer is gone.
bool sendAll(int fd, const void* data, std::size_t n);
/// Reads exactly n bytes; false at end of stream or on an error.
bool receiveAll(int fd, void* data, std::size_t n);

}  // namespace isopoint::worker
