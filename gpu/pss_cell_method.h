// The PSS by the cell scheme on the GL backend (core/cell_fits.h; share/shaders/pss_cells.frag):
// the cells' fits uploaded once as storage buffers, then one full-screen pass a frame.
#pragma once

#include "core/cell_fits.h"
#include "core/occupancy.h"
#include "core/pss.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

class PssCellMethod final : public SceneMethod {
 public:
  /// Uploads the table, frees it, then uploads the volume and its brick flags: the table's host
  /// copy is gone before the texture, the render's memory peak, is made.
  PssCellMethod(const PssVolume& volume, const BrickOccupancy& occupancy, const PssParams& params, CellFitTable table,
                Counters counters, TexturePrecision precision);
  [[nodiscard]] const char* name() const override { return name_; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;
  /// The table's counts (the frame's pixels are counted on the image).
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  const char* name_;
  Buffer brickBase_, slots_, fits_;
  VolumeTexture volume_;  // made after the buffers (declaration order), once the table is freed
  Texture bricks_;
  Program program_;
  VertexArray vao_;
  Counters counters_;
};

}  // namespace isopoint::gpu
