#include "core/fields.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "core/huge_pages.h"
#include "core/occupancy.h"

namespace isopoint {

namespace {

int below(int i) { return i > 0 ? i - 1 : 0; }
int above(int i, int n) { return i + 1 < n ? i + 1 : n - 1; }

// The per-voxel formula divides its Sobel sum by span * spacing; the sums here carry integer
// weights [1 2 1] x [1 2 1], 16 times that sum, and one multiply replaces the division. The span
// of 1e300 on an axis of length 1 keeps the formula's exact zero (and its inf / 1e300 = inf).
double axisScale(int i, int n, double spacing) {
  const double span = n == 1 ? 1e300 : (i == 0 || i == n - 1 ? 1.0 : 2.0);
  return 1.0 / (16.0 * span * spacing);
}

// Every difference is taken in float, as the per-voxel formula takes it (atClamped - atClamped),
// and only the smoothing runs in double: the double sums of float differences are then exact for
// all but extreme dynamic ranges, so the result matches the formula to the last float bit.

// out = Dx(a) + 2 Dx(b) + Dx(c): the x difference of three rows, smoothed across them.
void xDiffAcross(const float* a, const float* b, const float* c, int nx, double* out) {
  auto at = [&](const float* r, int i) { return double(float(r[above(i, nx)] - r[below(i)])); };
  out[0] = at(a, 0) + 2.0 * at(b, 0) + at(c, 0);
  for (int i = 1; i < nx - 1; ++i) {
    const float da = a[i + 1] - a[i - 1], db = b[i + 1] - b[i - 1], dc = c[i + 1] - c[i - 1];
    out[i] = double(da) + 2.0 * double(db) + double(dc);
  }
  if (nx > 1) out[nx - 1] = at(a, nx - 1) + 2.0 * at(b, nx - 1) + at(c, nx - 1);
}

// out = hi - lo, per element, in float.
void rowDiff(const float* hi, const float* lo, int nx, double* out) {
  for (int i = 0; i < nx; ++i) out[i] = double(float(hi[i] - lo[i]));
}

// out = (aHi - aLo) + 2 (bHi - bLo) + (cHi - cLo): a difference across rows, smoothed across slices.
void diffAcross(const float* aHi, const float* aLo, const float* bHi, const float* bLo, const float* cHi,
                const float* cLo, int nx, double* out) {
  for (int i = 0; i < nx; ++i) {
    const float da = aHi[i] - aLo[i], db = bHi[i] - bLo[i], dc = cHi[i] - cLo[i];
    out[i] = double(da) + 2.0 * double(db) + double(dc);
  }
}

void smoothAcross(const double* a, const double* b, const double* c, int nx, double* out) {
  for (int i = 0; i < nx; ++i) out[i] = a[i] + 2.0 * b[i] + c[i];
}

// One output row: tx is already smoothed across y and z, ry and rz still need [1 2 1] along x.
// The components go to float rows first, where the loop vectorises, and are interleaved after.
void writeRow(const double* tx, const double* ry, const double* rz, int nx, double sxBorder, double sxInner,
              double sy, double sz, float* rows, glm::vec3* out) {
  float* gx = rows;
  float* gy = rows + nx;
  float* gz = gy + nx;
  auto border = [&](int i) {
    gx[i] = float(tx[i] * sxBorder);
    gy[i] = float((ry[below(i)] + 2.0 * ry[i] + ry[above(i, nx)]) * sy);
    gz[i] = float((rz[below(i)] + 2.0 * rz[i] + rz[above(i, nx)]) * sz);
  };
  border(0);
  for (int i = 1; i < nx - 1; ++i) {
    gx[i] = float(tx[i] * sxInner);
    gy[i] = float((ry[i - 1] + 2.0 * ry[i] + ry[i + 1]) * sy);
    gz[i] = float((rz[i - 1] + 2.0 * rz[i] + rz[i + 1]) * sz);
  }
  if (nx > 1) border(nx - 1);
  for (int i = 0; i < nx; ++i) out[i] = glm::vec3(gx[i], gy[i], gz[i]);
}

struct RowScratch {
  std::vector<double> sums;
  std::vector<float> components;
};

// Rows [j0, j1) of slice k, row j written to rowOut(j) (nx voxels). Along y the chunk keeps a
// window of three rows of partial sums (x differences smoothed across z, z differences), so each
// is made once per row, not three times.
template <class RowOut>
void sobelRows(const Grid& grid, int k, int j0, int j1, RowScratch& scratch, RowOut rowOut) {
  const glm::ivec3 n = grid.dims;
  const int nx = n.x;
  const std::size_t sliceSize = std::size_t(n.x) * std::size_t(n.y);
  const float* sm = grid.values.data() + std::size_t(below(k)) * sliceSize;
  const float* s0 = grid.values.data() + std::size_t(k) * sliceSize;
  const float* sp = grid.values.data() + std::size_t(above(k, n.z)) * sliceSize;
  auto row = [&](const float* slice, int j) { return slice + std::size_t(j) * std::size_t(nx); };

  scratch.sums.resize(std::size_t(nx) * 9);
  scratch.components.resize(std::size_t(nx) * 3);
  double* tz[3];
  double* dz[3];
  for (int r = 0; r < 3; ++r) {
    tz[r] = scratch.sums.data() + std::size_t(nx) * r;
    dz[r] = scratch.sums.data() + std::size_t(nx) * (3 + r);
  }
  double* tx = scratch.sums.data() + std::size_t(nx) * 6;
  double* ry = tx + nx;
  double* rz = ry + nx;
  float* rows = scratch.components.data();
  auto fill = [&](int slot, int j) {
    xDiffAcross(row(sm, j), row(s0, j), row(sp, j), nx, tz[slot]);
    rowDiff(row(sp, j), row(sm, j), nx, dz[slot]);
  };
  fill(0, below(j0));
  fill(1, j0);
  fill(2, above(j0, n.y));

  const double sxInner = axisScale(nx > 2 ? 1 : 0, nx, grid.spacing.x);
  const double sxBorder = axisScale(0, nx, grid.spacing.x);
  const double sz = axisScale(k, n.z, grid.spacing.z);
  for (int j = j0; j < j1; ++j) {
    if (j > j0) {
      std::swap(tz[0], tz[1]), std::swap(tz[1], tz[2]);
      std::swap(dz[0], dz[1]), std::swap(dz[1], dz[2]);
      fill(2, above(j, n.y));
    }
    const int jm = below(j), jp = above(j, n.y);
    smoothAcross(tz[0], tz[1], tz[2], nx, tx);
    diffAcross(row(sm, jp), row(sm, jm), row(s0, jp), row(s0, jm), row(sp, jp), row(sp, jm), nx, ry);
    smoothAcross(dz[0], dz[1], dz[2], nx, rz);
    writeRow(tx, ry, rz, nx, sxBorder, sxInner, axisScale(j, n.y, grid.spacing.y), sz, rows, rowOut(j));
  }
}

}  // namespace

std::vector<glm::vec3> sobelGradient(const Grid& grid) {
  std::vector<glm::vec3> out;
  reserveHugePages(out, grid.voxelCount());
  out.resize(grid.voxelCount());
  const glm::ivec3 n = grid.dims;
  if (out.empty()) return out;
  // Slabs of whole slices when there are enough of them; the row grain keeps thin volumes split
  // across both cores while bounding the window's two warm-up rows per chunk.
  tbb::parallel_for(tbb::blocked_range2d<int>(0, n.z, 1, 0, n.y, 32), [&](const tbb::blocked_range2d<int>& r) {
    RowScratch scratch;
    for (int k = r.rows().begin(); k < r.rows().end(); ++k)
      sobelRows(grid, k, r.cols().begin(), r.cols().end(), scratch,
                [&](int j) { return out.data() + grid.index(0, j, k); });
  });
  return out;
}

GradientField GradientField::dense(const Grid& grid) {
  GradientField f;
  f.dims_ = grid.dims;
  f.values_ = sobelGradient(grid);
  return f;
}

GradientField GradientField::nearSurface(const Grid& grid, const BrickOccupancy& occupancy) {
  GradientField f;
  f.dims_ = grid.dims;
  f.bricks_ = (grid.dims + kMask) >> kShift;
  f.slots_.assign(std::size_t(f.bricks_.x) * f.bricks_.y * f.bricks_.z, -1);
  if (f.slots_.empty()) return f;
  // An occupied cell brick b spans voxels [s b, s (b + 1)]; with its neighbours, [s (b - 1), s (b + 2)].
  const glm::ivec3 cellBricks = occupancy.brickDims();
  const int s = occupancy.brickSize();
  std::vector<std::uint8_t> keep(f.slots_.size(), 0);
  for (int bz = 0; bz < cellBricks.z; ++bz)
    for (int by = 0; by < cellBricks.y; ++by)
      for (int bx = 0; bx < cellBricks.x; ++bx) {
        if (!occupancy.occupied(bx, by, bz)) continue;
        const glm::ivec3 b(bx, by, bz);
        const glm::ivec3 lo = glm::max((b - 1) * s, glm::ivec3(0)) >> kShift;
        const glm::ivec3 hi = glm::min((b + 2) * s, grid.dims - 1) >> kShift;
        for (int z = lo.z; z <= hi.z; ++z)
          for (int y = lo.y; y <= hi.y; ++y)
            for (int x = lo.x; x <= hi.x; ++x) keep[(std::size_t(z) * f.bricks_.y + y) * f.bricks_.x + x] = 1;
      }
  std::int32_t kept = 0;
  for (std::size_t b = 0; b < keep.size(); ++b)
    if (keep[b]) f.slots_[b] = kept++;
  reserveHugePages(f.values_, std::size_t(kept) * kBrickVoxels);
  f.values_.resize(std::size_t(kept) * kBrickVoxels);
  // Whole rows by the dense field's own code (so the kept values are its bits), only for the rows
  // of brick rows that keep a brick; each row's kept bricks are copied into their blocks.
  const int nx = grid.dims.x;
  tbb::parallel_for(tbb::blocked_range2d<int>(0, f.bricks_.z, 1, 0, f.bricks_.y, 1), [&](const tbb::blocked_range2d<int>& r) {
    RowScratch scratch;
    std::vector<glm::vec3> rows(std::size_t(nx) << kShift);
    for (int bz = r.rows().begin(); bz < r.rows().end(); ++bz)
      for (int by = r.cols().begin(); by < r.cols().end(); ++by) {
        const std::int32_t* rowSlots = f.slots_.data() + (std::size_t(bz) * f.bricks_.y + by) * f.bricks_.x;
        if (std::all_of(rowSlots, rowSlots + f.bricks_.x, [](std::int32_t v) { return v < 0; })) continue;
        const int j0 = by << kShift, j1 = std::min(j0 + 8, grid.dims.y);
        for (int k = bz << kShift; k < std::min((bz + 1) << kShift, grid.dims.z); ++k) {
          sobelRows(grid, k, j0, j1, scratch, [&](int j) { return rows.data() + std::size_t(j - j0) * nx; });
          for (int bx = 0; bx < f.bricks_.x; ++bx) {
            if (rowSlots[bx] < 0) continue;
            glm::vec3* block = f.values_.data() + std::size_t(rowSlots[bx]) * kBrickVoxels + (std::size_t(k & kMask) << (2 * kShift));
            const int i0 = bx << kShift, i1 = std::min(i0 + 8, nx);
            for (int j = j0; j < j1; ++j)
              std::copy(rows.data() + std::size_t(j - j0) * nx + i0, rows.data() + std::size_t(j - j0) * nx + i1,
                        block + (std::size_t(j - j0) << kShift));
          }
        }
      }
  });
  return f;
}

void GradientField::slab(const Grid& grid, int z0, int z1, glm::vec3* out) const {
  const int nx = dims_.x, ny = dims_.y;
  const std::size_t sliceVoxels = std::size_t(nx) * ny;
  if (z1 <= z0 || sliceVoxels == 0) return;
  if (!released_ && slots_.empty()) {
    std::copy(values_.begin() + std::ptrdiff_t(std::size_t(z0) * sliceVoxels),
              values_.begin() + std::ptrdiff_t(std::size_t(z1) * sliceVoxels), out);
    return;
  }
  // One task per slice and row of bricks (8 rows), each row written whole: kept bricks' spans from
  // the values or the Sobel rows, zero elsewhere.
  const int brickRows = slots_.empty() ? (ny + 31) / 32 : bricks_.y;
  const int rowsPerTask = slots_.empty() ? 32 : 8;
  tbb::parallel_for(tbb::blocked_range2d<int>(z0, z1, 1, 0, brickRows, 1), [&](const tbb::blocked_range2d<int>& r) {
    RowScratch scratch;
    std::vector<glm::vec3> rows;
    for (int k = r.rows().begin(); k < r.rows().end(); ++k)
      for (int by = r.cols().begin(); by < r.cols().end(); ++by) {
        const int j0 = by * rowsPerTask, j1 = std::min(j0 + rowsPerTask, ny);
        glm::vec3* first = out + std::size_t(k - z0) * sliceVoxels + std::size_t(j0) * nx;
        if (slots_.empty()) {  // a released dense field: every row computed again
          sobelRows(grid, k, j0, j1, scratch, [&](int j) { return first + std::size_t(j - j0) * nx; });
          continue;
        }
        const std::int32_t* rowSlots = slots_.data() + (std::size_t(k >> kShift) * bricks_.y + by) * bricks_.x;
        std::fill(first, first + std::size_t(j1 - j0) * nx, glm::vec3(0.0f));
        if (std::all_of(rowSlots, rowSlots + bricks_.x, [](std::int32_t v) { return v < 0; })) continue;
        if (released_) {
          rows.resize(std::size_t(nx) * (j1 - j0));
          sobelRows(grid, k, j0, j1, scratch, [&](int j) { return rows.data() + std::size_t(j - j0) * nx; });
        }
        for (int bx = 0; bx < bricks_.x; ++bx) {
          if (rowSlots[bx] < 0) continue;
          const int i0 = bx << kShift, i1 = std::min(i0 + 8, nx);
          for (int j = j0; j < j1; ++j) {
            glm::vec3* dst = first + std::size_t(j - j0) * nx;
            if (released_) {
              std::copy(rows.data() + std::size_t(j - j0) * nx + i0, rows.data() + std::size_t(j - j0) * nx + i1, dst + i0);
            } else {
              const glm::vec3* block = values_.data() + std::size_t(rowSlots[bx]) * kBrickVoxels +
                                       (std::size_t(k & kMask) << (2 * kShift)) + (std::size_t(j & kMask) << kShift);
              std::copy(block, block + (i1 - i0), dst + i0);
            }
          }
        }
      }
  });
}

void GradientField::release() {
  std::vector<glm::vec3>().swap(values_);
  released_ = true;
}

void GradientView::slab(const Grid& grid, int z0, int z1, glm::vec3* out) const {
  if (field_) {
    field_->slab(grid, z0, z1, out);
    return;
  }
  const std::size_t sliceVoxels = std::size_t(grid.dims.x) * grid.dims.y;
  std::copy(dense_ + std::size_t(z0) * sliceVoxels, dense_ + std::size_t(z1) * sliceVoxels, out);
}

double GradientField::maxNorm() const {
  if (released_) throw std::logic_error("GradientField::maxNorm after release(): the values are gone");
  return maxGradientNorm(values_);
}

const std::vector<glm::vec3>& GradientField::denseValues() const {
  if (released_) throw std::logic_error("GradientField::denseValues after release(): the values are gone");
  static const std::vector<glm::vec3> none;
  return slots_.empty() ? values_ : none;
}

double GradientField::storedFraction() const {
  const double voxels = double(dims_.x) * dims_.y * dims_.z;
  if (slots_.empty() || voxels == 0) return 1.0;
  double stored = 0;
  for (int bz = 0; bz < bricks_.z; ++bz)
    for (int by = 0; by < bricks_.y; ++by)
      for (int bx = 0; bx < bricks_.x; ++bx)
        if (slots_[(std::size_t(bz) * bricks_.y + by) * bricks_.x + bx] >= 0)
          stored += double(std::min(8, dims_.x - 8 * bx)) * std::min(8, dims_.y - 8 * by) * std::min(8, dims_.z - 8 * bz);
  return stored / voxels;
}

double maxGradientNorm(const std::vector<glm::vec3>& gradient) {
  // sqrt is monotonic, so the largest length is the root of the largest squared length; the
  // comparison skips NaN as std::max(m, NaN) does in a serial scan.
  const float best = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, gradient.size(), 1 << 16), 0.0f,
      [&](const tbb::blocked_range<std::size_t>& r, float m) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          const float d = glm::dot(gradient[i], gradient[i]);
          m = d > m ? d : m;
        }
        return m;
      },
      [](float a, float b) { return std::max(a, b); });
  return double(std::sqrt(best));
}

Grid binomialSmooth(const Grid& grid, SmoothBorder border) {
  Grid out = grid;
  std::vector<float> tmp(grid.values.size());
  const float w[3] = {0.25f, 0.5f, 0.25f};
  const glm::ivec3 n = grid.dims;
  for (int axis = 0; axis < 3; ++axis) {
    const std::vector<float>& src = out.values;  // the input's copy, or the axes filtered so far
    tbb::parallel_for(0, n.z, [&](int k) {
      for (int j = 0; j < n.y; ++j)
        for (int i = 0; i < n.x; ++i) {
          const glm::ivec3 v(i, j, k);
          auto at = [&](int d) {
            glm::ivec3 o = v;
            o[axis] += d;
            if (o[axis] >= 0 && o[axis] < n[axis]) return src[grid.index(o.x, o.y, o.z)];
            glm::ivec3 inner = v;  // the border voxel v and its neighbour inside
            inner[axis] = std::clamp(v[axis] - d, 0, n[axis] - 1);
            const float f0 = src[grid.index(v.x, v.y, v.z)];
            return border == SmoothBorder::Linear ? 2.0f * f0 - src[grid.index(inner.x, inner.y, inner.z)] : f0;
          };
          tmp[grid.index(i, j, k)] = w[0] * at(-1) + w[1] * at(0) + w[2] * at(1);
        }
    });
    out.values.swap(tmp);
  }
  return out;
}

double otsuThreshold(const Grid& grid) {
  auto [lo, hi] = finiteRange(grid.values);
  if (!(hi > lo)) return lo;
  const int bins = 256;
  std::vector<double> hist(bins, 0.0);
  for (float v : grid.values)
    if (std::isfinite(v)) hist[std::min(bins - 1, int((v - lo) / (hi - lo) * bins))] += 1;
  double total = 0, sumAll = 0;
  for (int i = 0; i < bins; ++i) {
    total += hist[i];
    sumAll += i * hist[i];
  }
  double wB = 0, sumB = 0, best = -1;
  int bestBin = bins / 2;
  for (int i = 0; i < bins; ++i) {
    wB += hist[i];
    if (wB == 0) continue;
    double wF = total - wB;
    if (wF == 0) break;
    sumB += i * hist[i];
    double mB = sumB / wB, mF = (sumAll - sumB) / wF;
    double between = wB * wF * (mB - mF) * (mB - mF);
    if (between > best) {
      best = between;
      bestBin = i;
    }
  }
  return lo + (bestBin + 1.0) / bins * (hi - lo);
}

}  // namespace isopoint
