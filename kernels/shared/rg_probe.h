/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Sizes and key offsets of the shared structs, computed by the compiler that
 * builds this header: the device test compares the device's answer with the host's. */
#ifndef RG_PROBE_H
#define RG_PROBE_H

#include "rg_types.h"

#define RG_LAYOUT_PROBE_SIZE 31
#define RG_OFFSET_IN(var, field) ((rg_uint)((char*)&(var).field - (char*)&(var)))

RG_INLINE void rg_layout_probe(RG_GLOBAL rg_uint* out) {
  RgBvhNode node;
  RgTriangle tri;
  RgFace face;
  RgMesh mesh;
  RgInstance inst;
  RgMaterial mat;
  RgLight light;
  RgCamera cam;
  RgRay ray;
  RgHit hit;
  RgRenderParams params;
  RgBvhPair pair;
  RgBvhQuad quad;
  out[0] = (rg_uint)sizeof(RgBvhNode);
  out[1] = RG_OFFSET_IN(node, escape);
  out[2] = RG_OFFSET_IN(node, payload);
  out[3] = (rg_uint)sizeof(RgTriangle);
  out[4] = RG_OFFSET_IN(tri, id);
  out[5] = RG_OFFSET_IN(tri, cx);
  out[6] = (rg_uint)sizeof(RgFace);
  out[7] = RG_OFFSET_IN(face, material);
  out[8] = (rg_uint)sizeof(RgMesh);
  out[9] = RG_OFFSET_IN(mesh, tri_count);
  out[10] = (rg_uint)sizeof(RgInstance);
  out[11] = RG_OFFSET_IN(inst, mesh);
  out[12] = (rg_uint)sizeof(RgMaterial);
  out[13] = RG_OFFSET_IN(mat, illum);
  out[14] = (rg_uint)sizeof(RgLight);
  out[15] = RG_OFFSET_IN(light, cos_inner);
  out[16] = (rg_uint)sizeof(RgCamera);
  out[17] = RG_OFFSET_IN(cam, ux);
  out[18] = (rg_uint)sizeof(RgRay);
  out[19] = RG_OFFSET_IN(ray, dx);
  out[20] = (rg_uint)sizeof(RgHit);
  out[21] = (rg_uint)sizeof(RgRenderParams);
  out[22] = RG_OFFSET_IN(params, world_r);
  out[23] = RG_OFFSET_IN(hit, instance);
  out[24] = RG_OFFSET_IN(inst, o2w);
  out[25] = (rg_uint)sizeof(RgBvhPair);
  out[26] = RG_OFFSET_IN(pair, r_lo_x);
  out[27] = RG_OFFSET_IN(pair, right_count);
  out[28] = (rg_uint)sizeof(RgBvhQuad);
  out[29] = RG_OFFSET_IN(quad, hi_x);
  out[30] = RG_OFFSET_IN(quad, count);
}

#endif /* RG_PROBE_H */
