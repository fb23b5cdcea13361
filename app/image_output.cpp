#include "app/image_output.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include <OpenImageIO/imageio.h>

namespace isopoint {

namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

fs::path temporarySibling(const fs::path& target) { return temporarySiblingPath(target.string()); }
void commit(const fs::path& tmp, const std::string& path) { commitTemporary(tmp.string(), path); }

}  // namespace

bool isSupportedImagePath(const std::string& path) {
  std::string ext = lowerExtension(path);
  return ext == ".png" || ext == ".exr";
}


void writeImage(const std::string& path, const std::vector<std::uint8_t>& rgba, const HitImage& hits, const Camera& camera,
                const PatientFrame* patient) {
  const std::string ext = lowerExtension(path);
  if (ext != ".png" && ext != ".exr") throw std::runtime_error(path + ": unsupported image type (use .png or .exr)");
  const int w = hits.width, h = hits.height;
  requireWritableTarget(path);
  fs::path tmp = temporarySibling(path);
  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) throw std::runtime_error(path + ": cannot create image writer (" + OIIO::geterror() + ")");
  bool ok;
  if (ext == ".png") {
    std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3);
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i)
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    ok = out->open(tmp.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, rgb.data());
  } else {
    const int nc = 11;
    std::vector<float> px(std::size_t(w) * h * nc, 0.0f);
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i) {
      float* p = &px[i * nc];
      bool hit = hits.position[i].w > 0.5f;
      for (int c = 0; c < 3; ++c) p[c] = rgba[4 * i + c] / 255.0f;
      p[3] = hit ? 1.0f : 0.0f;
      glm::dvec3 pos(hits.position[i]);
      p[4] = hit ? float(camera.depth(pos)) : 0.0f;
      glm::dvec3 n(hits.normal[i]);
      if (patient) pos = patient->point(pos), n = patient->direction(n);
      for (int c = 0; c < 3; ++c) {
        p[5 + c] = hit ? float(n[c]) : 0.0f;
        p[8 + c] = hit ? float(pos[c]) : 0.0f;
      }
    }
    OIIO::ImageSpec spec(w, h, nc, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "A", "Z", "N.x", "N.y", "N.z", "P.x", "P.y", "P.z"};
    spec.alpha_channel = 3;
    spec.z_channel = 4;
    spec.attribute("compression", "zip");
    ok = out->open(tmp.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  }
  std::string err = ok ? std::string() : out->geterror();
  ok = out->close() && ok;
  out.reset();
  if (!ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    // OpenImageIO names the temporary file: the user gave the target.
    for (std::size_t at; (at = err.find(tmp.string())) != std::string::npos;) err.replace(at, tmp.string().size(), path);
    throw std::runtime_error(path + ": cannot write image (" + err + ")");
  }
  commit(tmp, path);
}

}  // namespace isopoint
