#include "gpu/program.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <glm/gtc/type_ptr.hpp>

#include "gpu/camera_block.h"

namespace isopoint::gpu {

std::string shareDirectory() {
  if (const char* env = std::getenv("ISOPOINT_SHARE"); env && *env) return env;
  // An installed tree: <prefix>/bin/isopoint beside <prefix>/share/isopoint/shaders.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / ISOPOINT_INSTALLED_SHARE;
    if (std::filesystem::is_directory(installed / "shaders", ec)) return installed.string();
  }
  return ISOPOINT_SHARE_DIR;
}

namespace {

std::string readShader(const std::string& file) {
  std::string path = shareDirectory() + "/shaders/" + file;
  std::ifstream in(path);
  if (!in) throw ShaderError(path + ": cannot open shader source");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string joined(const std::vector<std::string>& files) {
  std::string s;
  for (const std::string& f : files) s += (s.empty() ? "" : "+") + f;
  return s;
}

}  // namespace

Program::Program(const std::vector<ShaderStage>& stages, const std::vector<std::pair<std::string, std::string>>& defines,
                 const std::vector<std::string>& uniforms)
    : program_(ProgramObject::create()) {
  std::vector<GLuint> shaders;
  for (const ShaderStage& st : stages) {
    std::string src = "#version 450 core\n";
    for (const auto& [k, v] : defines) src += "#define " + k + " " + v + "\n";
    for (const std::string& f : st.files) src += "#line 1\n" + readShader(f) + "\n";
    label_ += (label_.empty() ? "" : ", ") + joined(st.files);
    GLuint sh = glCreateShader(st.type);
    const char* p = src.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      GLint len = 0;
      glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &len);
      std::string log(std::size_t(std::max(len, 1)), '\0');
      glGetShaderInfoLog(sh, len, nullptr, log.data());
      glDeleteShader(sh);
      for (GLuint s : shaders) glDeleteShader(s);
      throw ShaderError(shareDirectory() + "/shaders/" + joined(st.files) + ": compile failed:\n" + log);
    }
    glAttachShader(program_.id(), sh);
    shaders.push_back(sh);
  }
  glLinkProgram(program_.id());
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(program_.id(), GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(program_.id(), GL_INFO_LOG_LENGTH, &len);
    std::string log(std::size_t(std::max(len, 1)), '\0');
    glGetProgramInfoLog(program_.id(), len, nullptr, log.data());
    throw ShaderError(label_ + ": link failed:\n" + log);
  }
  // The camera block is declared once in GLSL (camera.glsl) and once in C++ (CameraBlock).
  GLuint block = glGetUniformBlockIndex(program_.id(), "CameraBlock");
  if (block != GL_INVALID_INDEX) {
    GLint size = 0, binding = -1;
    glGetActiveUniformBlockiv(program_.id(), block, GL_UNIFORM_BLOCK_DATA_SIZE, &size);
    glGetActiveUniformBlockiv(program_.id(), block, GL_UNIFORM_BLOCK_BINDING, &binding);
    if (size != GLint(sizeof(CameraBlock)) || binding != GLint(kCameraBlockBinding))
      throw ShaderError(label_ + ": CameraBlock has " + std::to_string(size) + " bytes at binding " + std::to_string(binding) +
                        "; gpu/camera_block.h expects " + std::to_string(sizeof(CameraBlock)) + " at " +
                        std::to_string(kCameraBlockBinding));
  }
  for (const std::string& u : uniforms) {
    // A declared uniform the compiler optimised away keeps location -1; setting it is harmless.
    locations_[u] = glGetUniformLocation(program_.id(), u.c_str());
    assigned_[u] = false;
  }
}

void Program::use() const { glUseProgram(program_.id()); }

GLint Program::location(const std::string& name) {
  auto it = locations_.find(name);
  if (it == locations_.end()) throw ShaderError(label_ + ": uniform '" + name + "' is not part of the declared interface");
  assigned_[name] = true;
  return it->second;
}

void Program::set(const std::string& name, int v) { glProgramUniform1i(program_.id(), location(name), v); }
void Program::set(const std::string& name, float v) { glProgramUniform1f(program_.id(), location(name), v); }
void Program::set(const std::string& name, const glm::vec3& v) {
  glProgramUniform3fv(program_.id(), location(name), 1, glm::value_ptr(v));
}
void Program::set(const std::string& name, const glm::ivec2& v) {
  glProgramUniform2iv(program_.id(), location(name), 1, glm::value_ptr(v));
}
void Program::set(const std::string& name, const glm::ivec3& v) {
  glProgramUniform3iv(program_.id(), location(name), 1, glm::value_ptr(v));
}
void Program::set(const std::string& name, const glm::mat4& v) {
  glProgramUniformMatrix4fv(program_.id(), location(name), 1, GL_FALSE, glm::value_ptr(v));
}

void Program::validate() const {
  for (const auto& [name, set] : assigned_)
    if (!set) throw ShaderError(label_ + ": uniform '" + name + "' was never set before drawing");
}

}  // namespace isopoint::gpu
