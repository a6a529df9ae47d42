/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Stackless walks of the escape-index traversal arrays, both modes:
 *  paper: top level over instances (median split), every triangle of a hit
 *         leaf's mesh tested, as in the 2016 RenderGirl paper;
 *  sah:   SAH top level over instances, then the instance's SAH bottom level.
 * and walks with a short stack, nearest child first:
 *  ordered: the sah trees as two-child nodes (RgBvhPair);
 *  wide:    the same bottom levels as four-child nodes (RgBvhQuad), whose
 *           boxes are tested in one four-lane step.
 * Hits at equal t are ordered by triangle id, then instance, so the answer
 * does not depend on the order in which a mode happens to visit them. */
#ifndef RG_TRAVERSE_H
#define RG_TRAVERSE_H

#include "rg_intersect.h"

typedef struct RgSceneView {
  RG_GLOBAL const RgBvhNode* top; /* paper, sah */
  RG_GLOBAL const RgBvhNode* bottom;
  RG_GLOBAL const RgBvhPair* top2; /* ordered */
  RG_GLOBAL const RgBvhPair* bottom2;
  RG_GLOBAL const RgBvhQuad* bottom4; /* wide */
  RG_GLOBAL const RgTriangle* tris;
  RG_GLOBAL const RgMesh* meshes;
  RG_GLOBAL const RgInstance* instances;
  rg_uint top_count;
  rg_uint mode;
  /* Transformed instances: the largest condition number of an instance's
   * 3 x 3 part (||o2w|| ||w2o||, max-row norms), and the largest |coordinate|
   * of a top-level box or a transformed instance's world origin; both 0 when
   * every instance is the identity (see rg_top_pad). */
  float top_cond;
  float top_extent;
} RgSceneView;

/* The scene's BVH mode. A program built for one mode (-DRG_KERNEL_MODE=m,
 * which the host passes on GPUs: core/src/render/program_options.cpp) has it
 * as a constant, so the other modes' walks, and the registers they would
 * hold, are left out of its kernels; the host never gives such a program a
 * scene of another mode. */
#ifdef RG_KERNEL_MODE
#define RG_SCENE_MODE(s) ((rg_uint)(RG_KERNEL_MODE))
#else
#define RG_SCENE_MODE(s) ((s)->mode)
#endif

/* How much the top level's world boxes grow for one ray. A transformed
 * instance's hits are found on the ray moved into object space, whose origin
 * and direction round there by about eps * cond * (|org| + |instance origin|
 * + |t dir|); mapped back, that ray is the world ray shifted by up to as much.
 * A world box grown by that bound is entered by the world ray no later than
 * the shifted ray enters the box itself, so culling by box and by the best t
 * agrees with the object-space tests whatever order instances are visited in
 * (a grazing ray 7e5 from the origin made sah and paper part by 2e-5 in t
 * before). |t dir| at a hit is at most |org| plus the largest box coordinate.
 * 0 when every instance is the identity: object rays are the world ray. */
#define RG_TOP_PAD_EPS (32.0f * 5.9604645e-8f)

RG_INLINE float rg_top_pad(const RgSceneView* s, rg_float3 org) {
  if (s->top_cond == 0.0f) return 0.0f;
  float o = rg_fmax(rg_fmax(rg_fabs(org.x), rg_fabs(org.y)), rg_fabs(org.z));
  return RG_TOP_PAD_EPS * s->top_cond * (2.0f * o + s->top_extent);
}

RG_INLINE RgHit rg_miss(void) {
  RgHit h;
  h.t = RG_INFINITY;
  h.u = 0.0f;
  h.v = 0.0f;
  h.triangle = RG_INVALID_ID;
  h.instance = RG_INVALID_ID;
  h.slot = RG_INVALID_ID;
  h.pad0 = 0u;
  h.pad1 = 0u;
  return h;
}

RG_INLINE rg_float3 rg_xform_point(RG_GLOBAL const float* m, rg_float3 p) {
  return rg_make_float3(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
                        m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]);
}

RG_INLINE rg_float3 rg_xform_vector(RG_GLOBAL const float* m, rg_float3 v) {
  return rg_make_float3(m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
                        m[8] * v.x + m[9] * v.y + m[10] * v.z);
}

/* World-space normal from an object-space one: the transpose of w2o's 3x3. */
RG_INLINE rg_float3 rg_xform_normal(RG_GLOBAL const float* m, rg_float3 n) {
  return rg_make_float3(m[0] * n.x + m[4] * n.y + m[8] * n.z, m[1] * n.x + m[5] * n.y + m[9] * n.z,
                        m[2] * n.x + m[6] * n.y + m[10] * n.z);
}

/* Nodes and triangles as the walk reads them. With RG_VECTOR_LOADS (the
 * default on every device) they come in 16-byte loads: the buffers are 64-byte
 * aligned and every record a multiple of 16 bytes, but a struct of floats alone
 * is only known to be 4-byte aligned, so field reads compile to one 4-byte load
 * each. Same values either way; the host always reads fields. */
typedef struct RgPairView {
  rg_float3 l_lo, l_hi, r_lo, r_hi;
  int left, right;
  rg_uint left_count, right_count;
} RgPairView;

typedef struct RgTriView {
  rg_float3 a, b, c;
  rg_uint id, instance;
} RgTriView;

typedef struct RgNodeView {
  rg_float3 lo, hi;
  int escape, payload;
} RgNodeView;

#if defined(__OPENCL_VERSION__) && defined(RG_VECTOR_LOADS)
RG_INLINE RgPairView rg_load_pair(RG_GLOBAL const RgBvhPair* n) {
  RG_GLOBAL const float4* q = (RG_GLOBAL const float4*)n;
  float4 a = q[0], b = q[1], c = q[2], d = q[3];
  RgPairView p;
  p.l_lo = a.xyz;
  p.left = as_int(a.w);
  p.l_hi = b.xyz;
  p.left_count = as_uint(b.w);
  p.r_lo = c.xyz;
  p.right = as_int(c.w);
  p.r_hi = d.xyz;
  p.right_count = as_uint(d.w);
  return p;
}

RG_INLINE RgTriView rg_load_triangle(RG_GLOBAL const RgTriangle* t) {
  RG_GLOBAL const float4* q = (RG_GLOBAL const float4*)t;
  float4 a = q[0], b = q[1], c = q[2];
  RgTriView v;
  v.a = a.xyz;
  v.id = as_uint(a.w);
  v.b = b.xyz;
  v.instance = as_uint(b.w);
  v.c = c.xyz;
  return v;
}

RG_INLINE RgNodeView rg_load_node(RG_GLOBAL const RgBvhNode* n) {
  RG_GLOBAL const float4* q = (RG_GLOBAL const float4*)n;
  float4 a = q[0], b = q[1];
  RgNodeView v;
  v.lo = a.xyz;
  v.escape = as_int(a.w);
  v.hi = b.xyz;
  v.payload = as_int(b.w);
  return v;
}
#else
RG_INLINE RgPairView rg_load_pair(RG_GLOBAL const RgBvhPair* n) {
  RgPairView p;
  p.l_lo = rg_make_float3(n->l_lo_x, n->l_lo_y, n->l_lo_z);
  p.left = n->left;
  p.l_hi = rg_make_float3(n->l_hi_x, n->l_hi_y, n->l_hi_z);
  p.left_count = n->left_count;
  p.r_lo = rg_make_float3(n->r_lo_x, n->r_lo_y, n->r_lo_z);
  p.right = n->right;
  p.r_hi = rg_make_float3(n->r_hi_x, n->r_hi_y, n->r_hi_z);
  p.right_count = n->right_count;
  return p;
}

RG_INLINE RgTriView rg_load_triangle(RG_GLOBAL const RgTriangle* t) {
  RgTriView v;
  v.a = rg_make_float3(t->ax, t->ay, t->az);
  v.id = t->id;
  v.b = rg_make_float3(t->bx, t->by, t->bz);
  v.instance = t->instance;
  v.c = rg_make_float3(t->cx, t->cy, t->cz);
  return v;
}

RG_INLINE RgNodeView rg_load_node(RG_GLOBAL const RgBvhNode* n) {
  RgNodeView v;
  v.lo = rg_make_float3(n->lo_x, n->lo_y, n->lo_z);
  v.escape = n->escape;
  v.hi = rg_make_float3(n->hi_x, n->hi_y, n->hi_z);
  v.payload = n->payload;
  return v;
}
#endif

/* Tests triangles [first, first + count) of the triangle array; returns 1 when
 * any_hit found one (the caller stops), else 0. Updates *hit on a better hit.
 * In a merged bottom level each triangle names its own instance. */
RG_HOT int rg_test_triangles_inline(const RgSceneView* s, const RgRayPre* r, rg_uint first, rg_uint count,
                                    rg_uint group_instance, int merged, float tmin, int any_hit, RgHit* hit) {
  for (rg_uint i = first; i < first + count; ++i) {
    RgTriView tri = rg_load_triangle(s->tris + i);
    rg_uint instance = merged ? tri.instance : group_instance;
    float t, u, v;
    /* Once a hit exists, accept t equal to it, so ties can be ordered below. */
    float limit = hit->triangle == RG_INVALID_ID ? hit->t : hit->t * RG_SLAB_SCALE;
    if (!rg_intersect_triangle(r, tri.a, tri.b, tri.c, tmin, limit, &t, &u, &v)) continue;
    /* Far from the origin a sliver's t rounds by far more than its box's slab
     * distances do (2e-5 of t at 7e5 from the origin, once). Culling compares
     * box entries with the best t, so a t before the ray enters the triangle's
     * own box would make the answer depend on the order of the walk: clamp t to
     * that entry, which no box containing the triangle is entered after. */
    float t_box;
    if (!rg_intersect_box_enter(r, rg_min3(rg_min3(tri.a, tri.b), tri.c), rg_max3(rg_max3(tri.a, tri.b), tri.c), tmin,
                                limit, &t_box))
      continue;
    t = rg_fmax(t, t_box);
    if (!(t < limit)) continue;
    int better = t < hit->t || (t == hit->t && (tri.id < hit->triangle ||
                                               (tri.id == hit->triangle && instance < hit->instance)));
    if (!better) continue;
    hit->t = t;
    hit->u = u;
    hit->v = v;
    hit->triangle = tri.id;
    hit->instance = instance;
    hit->slot = i;
    if (any_hit) return 1;
  }
  return 0;
}

/* What the two-child and stackless walks call, at two or more places each:
 * a copy of the triangle loop at each call site grows the walk's loop body
 * past what PoCL keeps fast (docs/KERNELS.md), so there the compiler decides.
 * The wide walk, with one call, inlines it. */
RG_INLINE int rg_test_triangles(const RgSceneView* s, const RgRayPre* r, rg_uint first, rg_uint count,
                                rg_uint group_instance, int merged, float tmin, int any_hit, RgHit* hit) {
  return rg_test_triangles_inline(s, r, first, count, group_instance, merged, tmin, any_hit, hit);
}

/* A stacked subtree is still worth entering: its box was entered no later
 * than the best hit (with the slab test's margin, so ties are kept). */
RG_INLINE int rg_still_open(float t_enter, float best) { return t_enter <= best * RG_SLAB_SCALE || best == RG_INFINITY; }

/* One step of an ordered walk after a node's two boxes were tested (leaf hits
 * already handled and cleared): enter the nearer hit child and push the other,
 * or pop the nearest stacked subtree still open. Returns 0 when the walk is done. */
RG_INLINE int rg_ordered_next(int left, int right, int hl, int hr, float tl, float tr, float best, int* stack_node,
                              float* stack_t, int* sp, int* cur) {
  if (hl && hr) {
    int near_first = tl <= tr;
    stack_node[*sp] = near_first ? right : left;
    stack_t[*sp] = near_first ? tr : tl;
    ++*sp;
    *cur = near_first ? left : right;
    return 1;
  }
  if (hl || hr) {
    *cur = hl ? left : right;
    return 1;
  }
  while (*sp > 0) {
    --*sp;
    if (rg_still_open(stack_t[*sp], best)) {
      *cur = stack_node[*sp];
      return 1;
    }
  }
  return 0;
}

/* Ordered walk of one instance's bottom level: both children's boxes from one
 * node, leaves tested at once, the nearer inner child entered first and the
 * other pushed with its entry distance. Returns 1 when any_hit found a hit. */
RG_INLINE int rg_trace_bottom_ordered(const RgSceneView* s, const RgRayPre* r, RgMesh mesh, rg_uint instance,
                                      int merged, float tmin, int any_hit, RgHit* hit) {
  if (mesh.node_count == 0u) return 0;
  RG_GLOBAL const RgBvhPair* nodes = s->bottom2 + mesh.node_offset;
  int stack_node[RG_STACK_SIZE];
  float stack_t[RG_STACK_SIZE];
  int sp = 0;
  int cur = 0;
  for (;;) {
    RgPairView n = rg_load_pair(nodes + cur);
    float tl, tr;
    int hl = rg_intersect_box_enter(r, n.l_lo, n.l_hi, tmin, hit->t, &tl);
    int hr = rg_intersect_box_enter(r, n.r_lo, n.r_hi, tmin, hit->t, &tr);
    if (hl && n.left < 0) {
      if (rg_test_triangles(s, r, mesh.tri_offset + (rg_uint)(~n.left), n.left_count, instance, merged, tmin,
                            any_hit, hit))
        return 1;
      hl = 0;
    }
    if (hr && n.right < 0) {
      if (rg_test_triangles(s, r, mesh.tri_offset + (rg_uint)(~n.right), n.right_count, instance, merged, tmin,
                            any_hit, hit))
        return 1;
      hr = 0;
    }
    if (!rg_ordered_next(n.left, n.right, hl, hr, tl, tr, hit->t, stack_node, stack_t, &sp, &cur)) return 0;
  }
}

/* The four boxes of a wide node against the ray: bit k of the result is set
 * when child k is present and its box meets [tmin, tmax]; t_enter[k] is its
 * entry distance. Each lane computes exactly what rg_intersect_box_enter does
 * for that box (the same operations in the same order), so the wide walk culls
 * as the two-child one does. On the device the lanes are one float4 each; the
 * host runs the scalar form. */
#ifdef __OPENCL_VERSION__
/* rg_static_slab for four boxes at once. */
RG_INLINE void rg_static_slab4(float4 lo, float4 hi, float o, float4* tn, float4* tf) {
  const int4 inside = islessequal(lo, (float4)(o)) & islessequal((float4)(o), hi);
  *tn = select((float4)(RG_INFINITY), (float4)(-RG_INFINITY), inside);
  *tf = select((float4)(-RG_INFINITY), (float4)(RG_INFINITY), inside);
}

RG_HOT int rg_quad_enter(const RgRayPre* r, RG_GLOBAL const RgBvhQuad* node, float tmin, float tmax,
                         float4* t_enter, int4* child, uint4* count) {
  RG_GLOBAL const float4* q = (RG_GLOBAL const float4*)node;
  const float4 lox = q[0], loy = q[1], loz = q[2], hix = q[3], hiy = q[4], hiz = q[5];
  *child = as_int4(q[6]);
  *count = as_uint4(q[7]);
  float4 t0x = (lox - r->org.x) * r->inv_dir.x, t1x = (hix - r->org.x) * r->inv_dir.x;
  float4 t0y = (loy - r->org.y) * r->inv_dir.y, t1y = (hiy - r->org.y) * r->inv_dir.y;
  float4 t0z = (loz - r->org.z) * r->inv_dir.z, t1z = (hiz - r->org.z) * r->inv_dir.z;
  float4 tnx = rg_slab_min(t0x, t1x), tfx = rg_slab_max(t0x, t1x);
  float4 tny = rg_slab_min(t0y, t1y), tfy = rg_slab_max(t0y, t1y);
  float4 tnz = rg_slab_min(t0z, t1z), tfz = rg_slab_max(t0z, t1z);
  if (r->zero_mask) { /* rare: rays exactly along an axis or a coordinate plane */
    if (r->zero_mask & 1) rg_static_slab4(lox, hix, r->org.x, &tnx, &tfx);
    if (r->zero_mask & 2) rg_static_slab4(loy, hiy, r->org.y, &tny, &tfy);
    if (r->zero_mask & 4) rg_static_slab4(loz, hiz, r->org.z, &tnz, &tfz);
  }
  float4 t_near = rg_slab_max(rg_slab_max(tnx, tny), rg_slab_max(tnz, (float4)(tmin)));
  float4 t_far = rg_slab_min(rg_slab_min(rg_slab_min(tfx, tfy), tfz), (float4)(tmax)) * RG_SLAB_SCALE;
  *t_enter = t_near;
  int4 hit = islessequal(t_near, t_far) & ((*child >= 0) | (*count != (uint4)(0u)));
  return (hit.x ? 1 : 0) | (hit.y ? 2 : 0) | (hit.z ? 4 : 0) | (hit.w ? 8 : 0);
}
#endif

/* Ordered walk of one instance's bottom level in the wide layout: every child
 * a node's boxes let in is stacked by entry distance, and the nearest open
 * entries are taken first (leaves tested, the first inner node entered). At
 * most three entries per level stay stacked. Returns 1 when any_hit found a hit. */
RG_HOT int rg_trace_bottom_wide(const RgSceneView* s, const RgRayPre* r, RgMesh mesh, rg_uint instance, int merged,
                                float tmin, int any_hit, RgHit* hit) {
  if (mesh.node_count == 0u) return 0;
  RG_GLOBAL const RgBvhQuad* nodes = s->bottom4 + mesh.node_offset;
  int stack_node[RG_WIDE_STACK_SIZE];
  float stack_t[RG_WIDE_STACK_SIZE];
  int sp = 0;
  int cur = 0;
  for (;;) {
    RG_GLOBAL const RgBvhQuad* n = nodes + cur;
    float te[RG_WIDE];
    int link[RG_WIDE];
    rg_uint cnt[RG_WIDE];
#ifdef __OPENCL_VERSION__
    float4 t4;
    int4 c4;
    uint4 n4;
    int mask = rg_quad_enter(r, n, tmin, hit->t, &t4, &c4, &n4);
    vstore4(t4, 0, te);
    vstore4(c4, 0, link);
    vstore4(n4, 0, cnt);
#else
    int mask = 0;
    for (int k = 0; k < RG_WIDE; ++k) {
      link[k] = n->child[k];
      cnt[k] = n->count[k];
      if (link[k] < 0 && cnt[k] == 0u) continue;
      rg_float3 lo = rg_make_float3(n->lo_x[k], n->lo_y[k], n->lo_z[k]);
      rg_float3 hi = rg_make_float3(n->hi_x[k], n->hi_y[k], n->hi_z[k]);
      if (rg_intersect_box_enter(r, lo, hi, tmin, hit->t, &te[k])) mask |= 1 << k;
    }
#endif
    /* Every child the boxes let in, pushed so that the nearest is on top (an
     * insertion sort of at most four); leaves go on the stack as
     * ~(first << RG_LEAF_COUNT_BITS | count). Then the nearest entries still
     * open are popped: leaves are tested there, in order of their boxes, so a
     * hit culls the farther ones, and the first inner node is entered. (Testing
     * a node's leaves before its inner children, as the two-child walk does,
     * would test a nearer inner child's triangles late, after farther leaves:
     * more triangle tests a ray, docs/KERNELS.md.) */
    const int base = sp;
    for (int k = 0; k < RG_WIDE; ++k) {
      if (!((mask >> k) & 1)) continue;
      int entry = link[k] >= 0 ? link[k] : ~(int)(((rg_uint)(~link[k]) << RG_LEAF_COUNT_BITS) | cnt[k]);
      int j = sp++;
      while (j > base && stack_t[j - 1] < te[k]) {
        stack_node[j] = stack_node[j - 1];
        stack_t[j] = stack_t[j - 1];
        --j;
      }
      stack_node[j] = entry;
      stack_t[j] = te[k];
    }
    for (;;) {
      if (sp == 0) return 0;
      --sp;
      if (!rg_still_open(stack_t[sp], hit->t)) continue;
      const int entry = stack_node[sp];
      if (entry >= 0) break;
      const rg_uint leaf = (rg_uint)(~entry);
      if (rg_test_triangles_inline(s, r, mesh.tri_offset + (leaf >> RG_LEAF_COUNT_BITS), leaf & (rg_uint)RG_LEAF_MAX_TRIS,
                            instance, merged, tmin, any_hit, hit))
        return 1;
    }
    cur = stack_node[sp];
  }
}

RG_HOT int rg_trace_instances(const RgSceneView* s, rg_float3 org, rg_float3 dir, const RgRayPre* world,
                              rg_uint first, rg_uint count, float tmin, int any_hit, RgHit* hit) {
  for (rg_uint k = first; k < first + count; ++k) {
    RG_GLOBAL const RgInstance* inst = s->instances + k;
    RgRayPre object_ray = *world;
    if ((inst->flags & RG_INSTANCE_IDENTITY) == 0u)
      object_ray = rg_ray_prepare(rg_xform_point(inst->w2o, org), rg_xform_vector(inst->w2o, dir));
    int merged = (inst->flags & RG_INSTANCE_MERGED) != 0u;
    const RgMesh mesh = s->meshes[inst->mesh];
    if (RG_SCENE_MODE(s) == RG_BVH_WIDE ? rg_trace_bottom_wide(s, &object_ray, mesh, k, merged, tmin, any_hit, hit)
                               : rg_trace_bottom_ordered(s, &object_ray, mesh, k, merged, tmin, any_hit, hit))
      return 1;
  }
  return 0;
}

/* Ordered walk of the top level (two-child nodes in both the ordered and the
 * wide mode); its leaves hand the ray to bottom levels. */
RG_INLINE RgHit rg_trace_ordered(const RgSceneView* s, rg_float3 org, rg_float3 dir, float tmin, float tmax,
                                 int any_hit) {
  RgHit hit = rg_miss();
  hit.t = tmax;
  if (s->top_count == 0u) {
    hit.t = RG_INFINITY;
    return hit;
  }
  RgRayPre world = rg_ray_prepare(org, dir);
  const float grow = rg_top_pad(s, org);
  const rg_float3 pad = rg_make_float3(grow, grow, grow);
  int stack_node[RG_STACK_SIZE];
  float stack_t[RG_STACK_SIZE];
  int sp = 0;
  int cur = 0;
  for (;;) {
    RgPairView n = rg_load_pair(s->top2 + cur);
    float tl, tr;
    int hl = rg_intersect_box_enter(&world, n.l_lo - pad, n.l_hi + pad, tmin, hit.t, &tl);
    int hr = rg_intersect_box_enter(&world, n.r_lo - pad, n.r_hi + pad, tmin, hit.t, &tr);
    if (hl && n.left < 0) {
      if (rg_trace_instances(s, org, dir, &world, (rg_uint)(~n.left), n.left_count, tmin, any_hit, &hit)) return hit;
      hl = 0;
    }
    if (hr && n.right < 0) {
      if (rg_trace_instances(s, org, dir, &world, (rg_uint)(~n.right), n.right_count, tmin, any_hit, &hit))
        return hit;
      hr = 0;
    }
    if (!rg_ordered_next(n.left, n.right, hl, hr, tl, tr, hit.t, stack_node, stack_t, &sp, &cur)) break;
  }
  if (hit.triangle == RG_INVALID_ID) hit.t = RG_INFINITY;
  return hit;
}

/* Closest hit (any_hit = 0) or any hit in (max(tmin, 0), tmax). */
RG_INLINE RgHit rg_trace(const RgSceneView* s, rg_float3 org, rg_float3 dir, float tmin, float tmax, int any_hit) {
  /* Nothing behind the origin: the conservative margins (RG_SLAB_SCALE on the
   * far distance and on the best t) widen only non-negative distances, so a
   * negative tmin (or a NaN one) counts as 0 and every mode culls alike. */
  tmin = rg_fmax(tmin, 0.0f);
  if (RG_SCENE_MODE(s) == RG_BVH_ORDERED || RG_SCENE_MODE(s) == RG_BVH_WIDE) return rg_trace_ordered(s, org, dir, tmin, tmax, any_hit);
  RgHit hit = rg_miss();
  hit.t = tmax;
  RgRayPre world = rg_ray_prepare(org, dir);
  const float grow = rg_top_pad(s, org);
  const rg_float3 pad = rg_make_float3(grow, grow, grow);
  rg_uint i = 0u;
  while (i < s->top_count) {
    RgNodeView node = rg_load_node(s->top + i);
    if (!rg_intersect_box(&world, node.lo - pad, node.hi + pad, tmin, hit.t)) {
      i = (rg_uint)node.escape;
      continue;
    }
    if (node.payload == RG_INNER_NODE) {
      ++i;
      continue;
    }
    rg_uint instance = (rg_uint)node.payload;
    RG_GLOBAL const RgInstance* inst = s->instances + instance;
    RgRayPre object_ray = world;
    if ((inst->flags & RG_INSTANCE_IDENTITY) == 0u)
      object_ray = rg_ray_prepare(rg_xform_point(inst->w2o, org), rg_xform_vector(inst->w2o, dir));
    RgMesh mesh = s->meshes[inst->mesh];
    /* A merged level's triangles name their own instances. */
    const int merged = (inst->flags & RG_INSTANCE_MERGED) != 0u;
    if (RG_SCENE_MODE(s) == RG_BVH_PAPER) {
      if (rg_test_triangles(s, &object_ray, mesh.tri_offset, mesh.tri_count, instance, 0, tmin, any_hit, &hit))
        return hit;
    } else {
      rg_uint j = 0u;
      while (j < mesh.node_count) {
        RgNodeView bn = rg_load_node(s->bottom + mesh.node_offset + j);
        if (!rg_intersect_box(&object_ray, bn.lo, bn.hi, tmin, hit.t)) {
          j = (rg_uint)bn.escape;
          continue;
        }
        if (bn.payload == RG_INNER_NODE) {
          ++j;
          continue;
        }
        rg_uint first = mesh.tri_offset + ((rg_uint)bn.payload >> RG_LEAF_COUNT_BITS);
        rg_uint count = (rg_uint)bn.payload & (rg_uint)RG_LEAF_MAX_TRIS;
        if (rg_test_triangles(s, &object_ray, first, count, instance, merged, tmin, any_hit, &hit)) return hit;
        j = (rg_uint)bn.escape;
      }
    }
    i = (rg_uint)node.escape;
  }
  if (hit.triangle == RG_INVALID_ID) hit.t = RG_INFINITY;
  return hit;
}

#endif /* RG_TRAVERSE_H */
