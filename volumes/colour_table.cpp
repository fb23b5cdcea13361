#include "volumes/colour_table.h"

#include <cerrno>
#include <cstdlib>
#include <map>
#include <sstream>
#include <vector>

#include "volumes/input_file.h"
#include "volumes/load.h"

namespace isopoint {

namespace {

constexpr std::uint64_t kMaxTableBytes = 64u << 20;

bool integer(const std::string& word, std::int64_t lo, std::int64_t hi, std::int64_t& out) {
  if (word.empty() || word.size() > 20) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(word.c_str(), &end, 10);
  if (errno != 0 || end != word.c_str() + word.size() || v < lo || v > hi) return false;
  out = v;
  return true;
}

}  // namespace

LabelPalette parseColourTable(const std::string& text, const std::string& source) {
  std::map<std::int64_t, LabelColour> rows;
  std::istringstream in(text);
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    const auto fail = [&](const std::string& why) { throw VolumeError(source, "line " + std::to_string(number) + ": " + why); };
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word && w.size() < 7;) w.push_back(word);
    if (w.empty()) continue;
    if (w.size() < 5 || w.size() > 6) fail("expected 'index name R G B [A]'");
    std::int64_t label = 0;
    if (!integer(w[0], 0, kMaxLabel, label)) fail("label '" + w[0] + "' is not an integer in 0.." + std::to_string(kMaxLabel));
    glm::vec3 rgb;
    for (int c = 0; c < 3; ++c) {
      std::int64_t v = 0;
      if (!integer(w[2 + c], 0, 255, v)) fail("colour component '" + w[2 + c] + "' is not an integer in 0..255");
      rgb[c] = float(v) / 255.0f;
    }
    if (w.size() == 6) {
      std::int64_t alpha = 0;
      if (!integer(w[5], 0, 255, alpha)) fail("alpha '" + w[5] + "' is not an integer in 0..255");
    }
    if (rows.count(label)) fail("label " + std::to_string(label) + " is listed twice");
    if (rows.size() >= kMaxColourTableRows) fail("more than " + std::to_string(kMaxColourTableRows) + " rows");
    rows.emplace(label, LabelColour{w[1], rgb});
  }
  if (rows.empty()) throw VolumeError(source, "no colour rows ('index name R G B [A]')");
  return LabelPalette(std::move(rows));
}

LabelPalette loadColourTable(const std::string& path) {
  RegularFile file(path);
  if (file.size() > kMaxTableBytes)
    throw VolumeError(path, "a colour table of " + std::to_string(file.size()) + " bytes is larger than the 64 MiB limit");
  const std::vector<std::uint8_t> bytes = file.readAll();
  return parseColourTable(std::string(bytes.begin(), bytes.end()), path);
}

}  // namespace isopoint
