// What `synthetic:` and `synthetic-points:` specs share: the `SHAPE,key=value,...` syntax, the
// n^3 grid frame (centre (n-1)/2 * spacing) and the analytic shapes placed in it, so that a point
// cloud and a volume of the same spec hold the same surface (DESIGN.md "Scenes").
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>

#include <glm/glm.hpp>

#include "core/shapes.h"

namespace isopoint {

/// A spec split into its shape name and its key=value pairs.
struct SyntheticSpec {
  std::string text;                          ///< the whole spec, for messages
  std::string shape;                         ///< the first item ("sphere", ...); may be empty
  std::map<std::string, double> numbers;     ///< keys with finite numeric values
  std::map<std::string, std::string> words;  ///< keys that take a word (`normals=exact`)
  /// The value of a numeric key, or `fallback` when it is absent.
  [[nodiscard]] double number(const std::string& key, double fallback) const;
  /// The value of a word key, or `fallback` when it is absent.
  [[nodiscard]] std::string word(const std::string& key, const std::string& fallback) const;
};

/// Splits `text` (which starts with `prefix`) into shape and pairs: keys in `wordKeys` take any
/// word, every other key a finite number; throws VolumeError naming the spec on a malformed item
/// or a key given twice.
[[nodiscard]] SyntheticSpec parseSyntheticSpec(const std::string& text, const std::string& prefix,
                                               const std::set<std::string>& wordKeys = {});
/// Throws VolumeError unless every key of `spec` is in `allowed`; `family` ("synthetic:sphere")
/// names the spec kind in the message.
void checkSyntheticKeys(const SyntheticSpec& spec, const std::set<std::string>& allowed, const std::string& family);
/// The grid size n (a whole number in [4, 1024]; `fallback` when absent).
[[nodiscard]] int syntheticN(const SyntheticSpec& spec, double fallback);
/// The seed (a whole number >= 0; 1 when absent).
[[nodiscard]] std::uint64_t syntheticSeed(const SyntheticSpec& spec);
/// The grid spacing sx, sy, sz in mm (positive; 1 when absent).
[[nodiscard]] glm::dvec3 syntheticSpacing(const SyntheticSpec& spec);

/// The geometry of a sphere, torus or cube spec in its grid frame (the keys radius, R and r, a).
struct SyntheticSurface {
  enum class Kind { Sphere, Torus, Cube };
  Kind kind = Kind::Sphere;
  glm::dvec3 centre{0.0};
  double radius = 0;       ///< sphere
  double majorRadius = 0;  ///< torus R (about the z axis through the centre)
  double minorRadius = 0;  ///< torus r
  double halfSide = 0;     ///< cube a
};

/// True for the shapes that SyntheticSurface describes (sphere, torus, cube).
[[nodiscard]] bool hasSyntheticSurface(const std::string& shape);
/// The surface of a sphere, torus or cube spec on an n^3 grid of `spacing` (default sizes n/3,
/// n/4 and n/10, n/4 of the smallest spacing); throws VolumeError on a size that is not positive.
[[nodiscard]] SyntheticSurface syntheticSurface(const SyntheticSpec& spec, int n, const glm::dvec3& spacing);
/// The analytic Shape of a surface, its CT profile `blur` mm wide.
[[nodiscard]] std::shared_ptr<const Shape> makeSyntheticShape(const SyntheticSurface& surface, double blur);

}  // namespace isopoint
