// What a SLIM is fitted to: oriented points. A volume gives its view-independent samples through
// the PSS cell fits (core/cell_fits.h): every surface-crossing cell's centre projected onto the
// PSS, with the fit's normal (issue 14's volume sampler; `extract` of issue 15 reuses it).
#pragma once

#include "core/cell_fits.h"
#include "core/point_cloud.h"
#include "core/slim.h"

namespace isopoint {

/// One point per fit of the table: the projection q and the fit's unit normal, turned to point
/// down the gradient (towards lower values: outward for the synthetic shapes and for bone or skin
/// in CT). The volume's analytic truth, if any, comes along.
[[nodiscard]] PointCloud orientedSamples(const CellFitTable& table, const PssVolume& volume);

}  // namespace isopoint
