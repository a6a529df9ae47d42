/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Every struct that crosses the host/device boundary, written once.
 * Rules: no float3 (16 bytes on the device, 12 on the host), no bool, size_t,
 * pointers or bit-fields; explicit padding; sizes are multiples of 16. */
#ifndef RG_TYPES_H
#define RG_TYPES_H

#include "rg_compat.h"

#define RG_INVALID_ID 0xFFFFFFFFu
#define RG_MAX_DEPTH_LIMIT 8
/* Pixel launches are one-dimensional, in RG_TILE x RG_TILE tiles (the host
 * sizes them, rg_tile_pixel in kernels/rg_render.cl maps them): work-groups of
 * adjacent pixels keep neighbouring rays together (coherent on GPUs), and PoCL
 * vectorises one-dimensional work-groups better than two-dimensional ones. */
#define RG_TILE 8u

/* Leaf payload of a bottom-level node: first triangle << RG_LEAF_COUNT_BITS | count. */
#define RG_LEAF_COUNT_BITS 4
#define RG_LEAF_MAX_TRIS 15
#define RG_INNER_NODE (-1)

/* BVH modes (RgRenderParams.bvh_mode). */
#define RG_BVH_PAPER 0
#define RG_BVH_SAH 1
#define RG_BVH_ORDERED 2
#define RG_BVH_WIDE 3

/* Entries of the ordered traversal's stack, per level; the builder bounds
 * every tree's depth below it (bvh_builder.h, kMaxSahDepth). */
#define RG_STACK_SIZE 64
/* The wide walk pushes up to RG_WIDE - 1 children a level. */
#define RG_WIDE 4
#define RG_WIDE_STACK_SIZE (3 * RG_STACK_SIZE)

/* Integrators (RgRenderParams.integrator). The device program holds the path
 * integrator only when built with RG_WITH_PATH (program_options.h). */
#define RG_INTEGRATOR_WHITTED 0u
#define RG_INTEGRATOR_PATH 1u

/* Light types. */
#define RG_LIGHT_POINT 0
#define RG_LIGHT_SUN 1
#define RG_LIGHT_SPOT 2

/* Instance flags. */
#define RG_INSTANCE_IDENTITY 1u
/* The instance stands for a group of untransformed instances sharing one
 * bottom level; each triangle names its own instance (RgTriangle.instance). */
#define RG_INSTANCE_MERGED 2u

/* AOV flags (RgRenderParams.aov_flags). */
#define RG_AOV_DEPTH 1u
#define RG_AOV_NORMAL 2u
#define RG_AOV_OBJECT 4u
#define RG_AOV_TRIANGLE 8u

/* One node of a flattened, pre-order BVH ("traversal array"), the layout of
 * the paper and sah modes. On a miss, or
 * after a leaf, the walk jumps to `escape`; on a hit of an inner node it goes
 * to the next entry. An escape equal to the node count ends the walk.
 * payload: RG_INNER_NODE for inner nodes; in a top level the instance index;
 * in a bottom level (first << RG_LEAF_COUNT_BITS) | count of a triangle range. */
typedef struct RgBvhNode {
  float lo_x, lo_y, lo_z;
  rg_int escape;
  float hi_x, hi_y, hi_z;
  rg_int payload;
} RgBvhNode;

/* A node of the ordered layout: the boxes of both children, so one fetch
 * decides which to visit and in what order. A child link >= 0 is an inner node
 * index; < 0 is a leaf whose first primitive is ~link (-link - 1) and whose
 * primitive count is the matching count (0 for an absent child, whose box is
 * empty). Bottom-level primitives are triangles, top-level ones instances. */
typedef struct RgBvhPair {
  float l_lo_x, l_lo_y, l_lo_z;
  rg_int left;
  float l_hi_x, l_hi_y, l_hi_z;
  rg_uint left_count;
  float r_lo_x, r_lo_y, r_lo_z;
  rg_int right;
  float r_hi_x, r_hi_y, r_hi_z;
  rg_uint right_count;
} RgBvhPair;

/* A node of the wide layout (the `wide` mode's bottom levels): the boxes of
 * four children side by side, one coordinate of all four per row, so a single
 * four-lane step tests them all. Links and counts as in RgBvhPair; an absent
 * child has count 0 and link ~0 and is never entered. 128 bytes. */
typedef struct RgBvhQuad {
  float lo_x[RG_WIDE], lo_y[RG_WIDE], lo_z[RG_WIDE];
  float hi_x[RG_WIDE], hi_y[RG_WIDE], hi_z[RG_WIDE];
  rg_int child[RG_WIDE];
  rg_uint count[RG_WIDE];
} RgBvhQuad;

/* A triangle as intersected: the exact vertices (edges would round and break
 * watertightness) and its load-order id. Stored in bottom-level leaf order. */
typedef struct RgTriangle {
  float ax, ay, az;
  rg_uint id;
  float bx, by, bz;
  rg_uint instance; /* in a merged bottom level: the instance it belongs to */
  float cx, cy, cz;
  rg_uint pad0;
} RgTriangle;

/* Per-triangle shading data in load order (indexed by RgTriangle.id). */
typedef struct RgFace {
  rg_int n0, n1, n2; /* normal indices, -1 for none (flat shading) */
  rg_uint material;
} RgFace;

/* A mesh: a range of bottom-level nodes and of triangles. */
typedef struct RgMesh {
  rg_uint node_offset;
  rg_uint node_count;
  rg_uint tri_offset;
  rg_uint tri_count;
} RgMesh;

/* An instance of a mesh. w2o and o2w are row-major 3x4 affine matrices:
 * rays go to object space through w2o, hit points back through o2w, and
 * normals to world space through the transpose of w2o's 3x3 part. */
typedef struct RgInstance {
  float w2o[12];
  float o2w[12];
  rg_uint mesh;
  rg_uint flags;
  rg_uint pad0, pad1;
} RgInstance;

typedef struct RgMaterial {
  float kd_r, kd_g, kd_b, ns;
  float ks_r, ks_g, ks_b, ni;
  float ke_r, ke_g, ke_b, dissolve;
  rg_uint illum;
  float reflectivity; /* mirror weight, from Ks when illum asks for reflection */
  float transmission; /* refracted weight, from 1 - d when illum asks for it */
  rg_uint fresnel;    /* 1: weights follow Schlick's Fresnel term */
  float roughness;    /* Pr, 0..1; < 0: absent */
  float metallic;     /* Pm, 0..1 */
  float pad0, pad1;
} RgMaterial;

typedef struct RgLight {
  float px, py, pz;
  rg_uint type;
  float dx, dy, dz; /* direction the light travels (sun, spot) */
  float intensity;
  float r, g, b;
  float cos_inner;
  float cos_outer;
  float pad0, pad1, pad2;
} RgLight;

/* Pinhole camera, precomputed on the host: right and up are scaled so that
 * pixel-plane offsets map to directions directly. */
typedef struct RgCamera {
  float px, py, pz;
  rg_uint width;
  float fx, fy, fz; /* forward, unit; plus right and up times the lens shift when shifted */
  rg_uint height;
  float rx, ry, rz; /* right * tan(fov/2) * aspect */
  float pad0;
  float ux, uy, uz; /* true up * tan(fov/2) */
  float pad1;
} RgCamera;

typedef struct RgRay {
  float ox, oy, oz, tmin;
  float dx, dy, dz, tmax;
} RgRay;

typedef struct RgHit {
  float t, u, v;
  rg_uint triangle; /* load-order id, RG_INVALID_ID on a miss */
  rg_uint instance; /* RG_INVALID_ID on a miss */
  rg_uint slot;     /* index in the triangle array (for shading), RG_INVALID_ID on a miss */
  rg_uint pad0, pad1;
} RgHit;

/* Rays traced by one work-item, by kind (the camera ray is implied). */
typedef struct RgRayCounts {
  rg_uint shadow;
  rg_uint secondary;
} RgRayCounts;

/* Counter slots of the ray-count buffer. */
#define RG_COUNT_PRIMARY 0
#define RG_COUNT_SHADOW 1
#define RG_COUNT_SECONDARY 2

/* Per-launch parameters, passed by value. */
typedef struct RgRenderParams {
  RgCamera camera;
  rg_uint y0, rows;           /* band of rows rendered by this launch */
  rg_uint sample, spp;        /* sample index rendered by this launch, and total */
  rg_uint max_depth;
  rg_uint light_count;
  rg_uint bvh_mode;
  rg_uint aov_flags;
  rg_uint top_node_count;
  rg_uint instance_count;
  rg_uint seed;
  rg_uint count_rays; /* 1: add this launch's rays to the counters (benchmarks) */
  float world_r, world_g, world_b;
  float top_cond;   /* see RgSceneView.top_cond */
  float top_extent; /* see RgSceneView.top_extent */
  rg_uint integrator; /* RG_INTEGRATOR_* */
  float pad2, pad3;
} RgRenderParams;

#ifdef __cplusplus
#include <cstddef>
static_assert(sizeof(RgBvhNode) == 32, "RgBvhNode layout");
static_assert(offsetof(RgBvhNode, escape) == 12 && offsetof(RgBvhNode, payload) == 28, "RgBvhNode offsets");
static_assert(sizeof(RgBvhPair) == 64 && offsetof(RgBvhPair, left) == 12 && offsetof(RgBvhPair, r_lo_x) == 32 &&
                  offsetof(RgBvhPair, right_count) == 60,
              "RgBvhPair layout");
static_assert(sizeof(RgBvhQuad) == 128 && offsetof(RgBvhQuad, hi_x) == 48 && offsetof(RgBvhQuad, child) == 96 &&
                  offsetof(RgBvhQuad, count) == 112,
              "RgBvhQuad layout");
static_assert(sizeof(RgTriangle) == 48 && offsetof(RgTriangle, id) == 12 && offsetof(RgTriangle, cx) == 32,
              "RgTriangle layout");
static_assert(sizeof(RgFace) == 16 && offsetof(RgFace, material) == 12, "RgFace layout");
static_assert(sizeof(RgMesh) == 16, "RgMesh layout");
static_assert(sizeof(RgInstance) == 112 && offsetof(RgInstance, o2w) == 48 && offsetof(RgInstance, mesh) == 96,
              "RgInstance layout");
static_assert(sizeof(RgMaterial) == 80 && offsetof(RgMaterial, illum) == 48 && offsetof(RgMaterial, roughness) == 64,
              "RgMaterial layout");
static_assert(sizeof(RgLight) == 64 && offsetof(RgLight, cos_inner) == 44, "RgLight layout");
static_assert(sizeof(RgCamera) == 64 && offsetof(RgCamera, width) == 12 && offsetof(RgCamera, ux) == 48,
              "RgCamera layout");
static_assert(sizeof(RgRay) == 32 && offsetof(RgRay, dx) == 16, "RgRay layout");
static_assert(sizeof(RgHit) == 32 && offsetof(RgHit, instance) == 16, "RgHit layout");
static_assert(sizeof(RgRenderParams) == 144 && offsetof(RgRenderParams, y0) == 64 &&
                  offsetof(RgRenderParams, world_r) == 112,
              "RgRenderParams layout");
#endif

#endif /* RG_TYPES_H */
