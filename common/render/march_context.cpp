#include "common/render/march_context.h"

#include <cstdint>

namespace zc::render {

MarchContext::MarchContext(const Scene& sc, SourceThread& thread)
    : scene(sc),
      camera(sc.camera()),
      frame(sc.voxel_frame()),
      table(sc.table().view()),
      box_min(sc.voxel_frame().box_min()),
      box_max(sc.voxel_frame().box_max()),
      vpv(sc.source().values_per_voxel()),
      n(sc.source().dims()),
      block_counts(sc.source().block_counts()),
      shade(sc.shaded()),
      shading(sc.request().tf.shading()),
      gradient_matrix(sc.voxel_frame().gradient_matrix()),
      bricks(sc.source(), thread, sc.shaded()),
      invisible_shift(sc.invisible_shifts()) {
  for (int a = 0; a < 3; ++a) top[a] = static_cast<double>(n[a] - 1);
  narrow = n[0] <= INT32_MAX && n[1] <= INT32_MAX && n[2] <= INT32_MAX;
  ert = sc.request().ert < 1.0 ? static_cast<float>(sc.request().ert) : INFINITY;
  // The entries i < clear_entries interpolate to α = 0 exactly (lo.a = d.a = 0).
  while (clear_entries < table.entries && table.steps[clear_entries].lo.a == 0.0f &&
         table.steps[clear_entries].d.a == 0.0f)
    ++clear_entries;
  if (sc.request().track_visible_cells)
    visible.assign(static_cast<size_t>(block_counts[0] * block_counts[1] * block_counts[2]), 0);
}

}  // namespace zc::render
