#include "gpu/pss_cell_method.h"

#include <stdexcept>

#include "gpu/ray_march.h"

namespace isopoint::gpu {

namespace {

std::vector<std::string> uniformNames() {
  std::vector<std::string> u = rayMarchUniformNames();
  for (const char* n : {"uCellBricks", "uCellTolerance", "uCellMaxShift", "uFallback", "uGradientNormals", "uFitSilhouettes"}) u.emplace_back(n);
  return u;
}

// One of the table's arrays as a storage buffer, its host copy freed.
template <class T>
Buffer storedAndFreed(std::vector<T>& data) {
  Buffer b = Buffer::create();
  storeBuffer(b, data);
  std::vector<T>().swap(data);
  return b;
}

}  // namespace

PssCellMethod::PssCellMethod(const PssVolume& volume, const BrickOccupancy& occupancy, const PssParams& params,
                             CellFitTable table, Counters counters, TexturePrecision precision)
    : name_(params.method == PssMethod::Predictor ? "predictor" : "pss"),
      brickBase_(storedAndFreed(table.brickBase)),
      slots_(storedAndFreed(table.slots)),
      fits_(storedAndFreed(table.fits)),
      volume_(volume.grid, volume.gradient, volume.maxGradient, precision, volume.uploadGivesBackValues,
              TextureLayout::ValueOnly),
      bricks_(brickTexture(occupancy)),
      program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}},
                {GL_FRAGMENT_SHADER,
                 {"camera.glsl", "kernel/dialect.glsl", "kernel/constants.glsl", "kernel/solvers.glsl", "kernel/fits.glsl",
                  "volume_texture.glsl", "raycast_march.glsl", "cell_fits.glsl", "kernel/cell_surface.glsl", "pss_cells.frag"}}},
               VolumeTexture::shaderDefines(TextureLayout::ValueOnly), uniformNames()),
      vao_(VertexArray::create()),
      counters_(std::move(counters)) {
  if (volume.surface.kind != SurfaceKind::Iso) throw std::invalid_argument("the cell scheme draws iso-surfaces only");
  setRayMarchUniforms(program_, volume_, volume.grid, volume.surface.iso, occupancy, RaycastParams{});
  const PssConstants c = pssConstants(params, volume.grid);
  program_.set("uCellBricks", table.bricks);
  program_.set("uCellTolerance", float(cellTolerance(c)));
  program_.set("uCellMaxShift", float(cellMaxShift(c)));
  program_.set("uFallback", params.fallback ? 1 : 0);
  program_.set("uGradientNormals", params.gradientNormals ? 1 : 0);
  program_.set("uFitSilhouettes", params.fitSilhouettes ? 1 : 0);
  checkGlError("PSS cell method set-up");
}

void PssCellMethod::draw(const FrameTargets&) {
  program_.validate();
  bindMarchPass(volume_, bricks_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, brickBase_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, slots_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, fits_.id());
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  checkGlError("PSS cell pass");
}

}  // namespace isopoint::gpu
