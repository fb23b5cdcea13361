// A small JSON writer for reports (objects, arrays, numbers, strings); non-finite numbers are
// written as null so a report is always valid JSON.
#pragma once

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace isopoint {

class JsonWriter {
 public:
  JsonWriter& beginObject(const std::string& key = "") { open(key, '{'); return *this; }
  JsonWriter& endObject() { close('}'); return *this; }
  JsonWriter& beginArray(const std::string& key = "") { open(key, '['); return *this; }
  JsonWriter& endArray() { close(']'); return *this; }
  JsonWriter& value(const std::string& key, double v) {
    prefix(key);
    if (std::isfinite(v)) {
      std::ostringstream s;
      s.precision(10);
      s << v;
      out_ << s.str();
    } else {
      out_ << "null";
    }
    return *this;
  }
  JsonWriter& value(const std::string& key, std::uint64_t v) { prefix(key); out_ << v; return *this; }
  JsonWriter& value(const std::string& key, int v) { prefix(key); out_ << v; return *this; }
  JsonWriter& value(const std::string& key, bool v) { prefix(key); out_ << (v ? "true" : "false"); return *this; }
  JsonWriter& value(const std::string& key, const std::string& v) { prefix(key); out_ << quote(v); return *this; }
  JsonWriter& value(const std::string& key, const char* v) { return value(key, std::string(v)); }
  /// Inserts already formatted JSON as a value.
  JsonWriter& raw(const std::string& key, const std::string& json) { prefix(key); out_ << json; return *this; }
  [[nodiscard]] std::string str() const { return out_.str() + "\n"; }

  static std::string quote(const std::string& s) {
    std::string r = "\"";
    for (char c : s) {
      switch (c) {
        case '"': r += "\\\""; break;
        case '\\': r += "\\\\"; break;
        case '\n': r += "\\n"; break;
        case '\t': r += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            r += buf;
          } else {
            r += c;
          }
      }
    }
    return r + "\"";
  }

 private:
  void prefix(const std::string& key) {
    if (!first_.empty()) {
      if (!first_.back()) out_ << ",";
      first_.back() = false;
      out_ << "\n" << std::string(2 * first_.size(), ' ');
    }
    if (!key.empty()) out_ << quote(key) << ": ";
  }
  void open(const std::string& key, char c) {
    prefix(key);
    out_ << c;
    first_.push_back(true);
  }
  void close(char c) {
    bool empty = first_.back();
    first_.pop_back();
    if (!empty) out_ << "\n" << std::string(2 * first_.size(), ' ');
    out_ << c;
  }
  std::ostringstream out_;
  std::vector<bool> first_;
};

}  // namespace isopoint
