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
  /// Uploads the volume, its brick flags and the table (which may be dropped afterwards).
  PssCellMethod(const PssVolume& volume, const BrickOccupancy& occupancy, const PssParams& params, const CellFitTable& table,
                Counters counters, TexturePrecision precision);
  [[nodiscard]] const char* name() const override { return name_; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;
  /// The table's counts (the frame's pixels are counted on the image).
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  const char* name_;
  VolumeTexture volume_;
  Texture bricks_;
  Program program_;
  VertexArray vao_;
  Buffer brickBase_, slots_, fits_;
  Counters counters_;
};

}  // namespace isopoint::gpu
