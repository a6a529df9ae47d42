/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Entry points: thin wrappers over the shared headers, one work-item per pixel. */
#include "shared/rg_probe.h"
#include "shared/rg_render.h"

#define RG_SCENE_ARGS                                                                                  \
  __global const RgBvhNode *top, __global const RgBvhNode *bottom, __global const RgTriangle *tris,    \
      __global const RgMesh *meshes, __global const RgInstance *instances
#define RG_SHADE_ARGS                                                                                  \
  __global const RgFace *faces, __global const float *normals, __global const RgMaterial *materials,   \
      __global const RgLight *lights

#define RG_SCENE_VIEW(p)                                                                               \
  RgSceneView scene;                                                                                   \
  scene.top = top;                                                                                     \
  scene.bottom = bottom;                                                                               \
  scene.top2 = (__global const RgBvhPair *)top; /* ordered mode: the same buffers hold pairs */       \
  scene.bottom2 = (__global const RgBvhPair *)bottom;                                                  \
  scene.bottom4 = (__global const RgBvhQuad *)bottom; /* wide mode */                                  \
  scene.tris = tris;                                                                                   \
  scene.meshes = meshes;                                                                               \
  scene.instances = instances;                                                                         \
  scene.top_count = (p).top_node_count;                                                                \
  scene.mode = (p).bvh_mode;                                                                           \
  scene.top_cond = (p).top_cond;                                                                       \
  scene.top_extent = (p).top_extent

#define RG_SHADE_VIEW(p, has_normals)                                                                  \
  RgShadeView shade;                                                                                   \
  shade.faces = faces;                                                                                 \
  shade.normals = normals;                                                                             \
  shade.materials = materials;                                                                         \
  shade.lights = lights;                                                                               \
  shade.light_count = (p).light_count;                                                                 \
  shade.has_normals = (has_normals);                                                                   \
  shade.world = (float3)((p).world_r, (p).world_g, (p).world_b)

inline int rg_tile_pixel(uint gid, uint width, uint rows, uint *x, uint *row) {
  uint tiles_x = (width + RG_TILE - 1u) / RG_TILE;
  uint tile = gid / (RG_TILE * RG_TILE), lane = gid % (RG_TILE * RG_TILE);
  *x = (tile % tiles_x) * RG_TILE + lane % RG_TILE;
  *row = (tile / tiles_x) * RG_TILE + lane / RG_TILE;
  return *x < width && *row < rows;
}

/* Adds sample p.sample of every pixel in rows [p.y0, p.y0 + p.rows) to accum. */
__kernel void rg_render_pass(RgRenderParams p, RG_SCENE_ARGS, RG_SHADE_ARGS, uint has_normals,
                             __global float4 *accum, __global uint *counters) {
  uint x, row;
  if (!rg_tile_pixel(get_global_id(0), p.camera.width, p.rows, &x, &row)) return;
  uint y = p.y0 + row;
  RG_SCENE_VIEW(p);
  RG_SHADE_VIEW(p, has_normals);
  RgRayCounts counts = {0u, 0u};
  float3 c = rg_render_sample(&scene, &shade, &p, x, y, p.sample, &counts);
  size_t index = (size_t)y * p.camera.width + x;
  accum[index] += (float4)(c, 1.0f);
  if (p.count_rays) { /* benchmarks only: counts are deterministic, so timed runs leave this off */
    atomic_inc(counters + RG_COUNT_PRIMARY);
    atomic_add(counters + RG_COUNT_SHADOW, counts.shadow);
    atomic_add(counters + RG_COUNT_SECONDARY, counts.secondary);
  }
}

/* AOVs of rows [p.y0, p.y0 + p.rows). */
__kernel void rg_aov(RgRenderParams p, RG_SCENE_ARGS, RG_SHADE_ARGS, uint has_normals, __global float *depth,
                     __global float4 *normal, __global uint *object, __global uint *triangle) {
  uint x, row;
  if (!rg_tile_pixel(get_global_id(0), p.camera.width, p.rows, &x, &row)) return;
  uint y = p.y0 + row;
  RG_SCENE_VIEW(p);
  RG_SHADE_VIEW(p, has_normals);
  float3 n;
  RgHit hit = rg_aov_pixel(&scene, &shade, &p, x, y, &n);
  size_t index = (size_t)y * p.camera.width + x;
  depth[index] = hit.t;
  normal[index] = (float4)(n, 0.0f);
  object[index] = hit.instance;
  triangle[index] = hit.triangle;
}

/* Closest-hit primary rays of the whole image, no shading (benchmarks). */
__kernel void rg_trace_camera(RgRenderParams p, RG_SCENE_ARGS, __global RgHit *hits) {
  uint x, y;
  if (!rg_tile_pixel(get_global_id(0), p.camera.width, p.camera.height, &x, &y)) return;
  RG_SCENE_VIEW(p);
  float3 org = (float3)(p.camera.px, p.camera.py, p.camera.pz);
  float3 dir = rg_camera_direction(&p.camera, (float)x + 0.5f, (float)y + 0.5f);
  hits[(size_t)y * p.camera.width + x] = rg_trace(&scene, org, dir, 0.0f, INFINITY, 0);
}

/* Arbitrary rays (tests and benchmarks). */
__kernel void rg_trace_rays(RgRenderParams p, RG_SCENE_ARGS, __global const RgRay *rays, uint count, uint any_hit,
                            __global RgHit *hits) {
  uint i = get_global_id(0);
  if (i >= count) return;
  RG_SCENE_VIEW(p);
  RgRay r = rays[i];
  hits[i] = rg_trace(&scene, (float3)(r.ox, r.oy, r.oz), (float3)(r.dx, r.dy, r.dz), r.tmin, r.tmax, (int)any_hit);
}


/* Sizes and offsets of the shared structs as this device lays them out. */
__kernel void rg_probe(__global uint *out) {
  if (get_global_id(0) == 0) rg_layout_probe(out);
}
