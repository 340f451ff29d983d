// The ray caster: docs/design.md §3 image formation over a VolumeSource, tile by tile.
//
//   Scene scene(source, request);           // immutable: camera, baked TF, visibility
//   RenderThread state;                     // one per thread: cells, bricks, tile workers
//   state.Worker(scene).RenderTile(rect, pixels);  // same pixels for any tiling and thread
//
// Its parts, one file each: scene.h (the request and what its tiles share), visibility.h
// (empty-space skipping), voxel_frame.h (where rays become voxel coordinates), brick_cache.h
// (the samples' bricks of voxels), ray_march.h (one ray: the definition), packet_kernel.h
// (rays in SIMD lanes, written once for every instruction set), tile_worker.h (a thread's tiles)
// and render_thread.h (what a thread keeps between frames and jobs).
#pragma once

#include "common/render/render_thread.h"
#include "common/render/scene.h"
#include "common/render/tile_worker.h"
#include "common/render/visibility.h"
