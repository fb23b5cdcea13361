// Shader programs loaded from share/shaders/, with compile and link errors that name the file and
// carry the info log, and a checked interface (DESIGN.md style rule 4): setting a uniform that was
// not declared, or drawing while a declared one is unset, throws with its name.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gpu/objects.h"

namespace isopoint::gpu {

/// Compile, link or interface error.
class ShaderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Folder holding shaders/: $ISOPOINT_SHARE; else an installed tree's share/isopoint beside the
/// executable's bin/; else the source tree's share/ (running from the build folder).
[[nodiscard]] std::string shareDirectory();

/// One stage: its GL type and the files concatenated to make its source (after a #version line
/// and the defines).
struct ShaderStage {
  GLenum type;
  std::vector<std::string> files;  ///< relative to share/shaders/
};

/// A linked program with a declared uniform interface.
class Program {
 public:
  /// Compiles and links; `defines` become #define lines; `uniforms` is the interface.
  Program(const std::vector<ShaderStage>& stages, const std::vector<std::pair<std::string, std::string>>& defines,
          const std::vector<std::string>& uniforms);
  void use() const;
  void set(const std::string& name, int v);
  void set(const std::string& name, float v);
  void set(const std::string& name, const glm::vec3& v);
  void set(const std::string& name, const glm::ivec2& v);
  void set(const std::string& name, const glm::ivec3& v);
  void set(const std::string& name, const glm::mat4& v);
  /// Throws ShaderError naming the first declared uniform never set.
  void validate() const;
  [[nodiscard]] GLuint id() const { return program_.id(); }

 private:
  GLint location(const std::string& name);
  ProgramObject program_;
  std::string label_;
  std::map<std::string, GLint> locations_;
  std::map<std::string, bool> assigned_;
};

}  // namespace isopoint::gpu
