/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Owen-scrambled Sobol sampler, shared by the device (OpenCL C 1.2) and the
 * host (C++, so unit tests run the very same code). The construction follows
 * Burley 2020, "Practical Hash-based Owen Scrambling" (JCGT 9(4)):
 *
 *  - Sobol points from 32-bit direction numbers (Joe and Kuo 2008,
 *    new-joe-kuo-6.21201, dimensions 1..RG_SOBOL_DIMS), written as constant
 *    tables;
 *  - nested uniform Owen scrambling of each coordinate with a hash that is a
 *    Laine-Karras style permutation (each output bit depends only on the bit
 *    itself and the bits below it, applied to the bit-reversed value), the
 *    variant of Vegdahl 2021 ("Building a better LK hash");
 *  - shuffling of the sample index by the same scramble (Owen-scrambling the
 *    index permutes it within aligned power-of-two blocks, so the first 2^k
 *    samples of every pixel are still a (0,k,2)-net) with a per-pixel seed,
 *    which decorrelates pixels;
 *  - higher dimensions padded with 2D pairs (Sobol dimensions 0 and 1): each
 *    dimension index gets its own shuffle and scramble seeds, hashed from the
 *    pixel seed and the index, so bounces are decorrelated from each other.
 *
 * Integer only except the final conversion; float only, no recursion, no
 * globals besides the constant table. See docs/SAMPLING.md. */
#ifndef RG_SAMPLER_H
#define RG_SAMPLER_H

#include "rg_camera.h" /* rg_reverse_bits */

#define RG_SOBOL_DIMS 8u
#define RG_SOBOL_BITS 32u

/* Largest float below 1: every sample lies in [0, 1). */
#define RG_ONE_MINUS_EPSILON 0x1.fffffep-1f

/* Dimension indices of the path tracer (docs/SAMPLING.md). 1D and 2D samples
 * share the numbering: each index has its own seeds, and its 1D sample has
 * seeds other than its 2D sample's. */
#define RG_SAMPLE_DIM_PIXEL 0u        /* 2D: jitter inside the pixel */
#define RG_SAMPLE_DIM_LENS 1u         /* 2D: aperture position */
#define RG_SAMPLE_DIM_BOUNCE_BASE 2u  /* first index of bounce 0 */
#define RG_SAMPLE_DIMS_PER_BOUNCE 4u
#define RG_SAMPLE_SLOT_LIGHT_SELECT 0u /* 1D: which light */
#define RG_SAMPLE_SLOT_LIGHT 1u        /* 2D: point on the light */
#define RG_SAMPLE_SLOT_BSDF 2u         /* 2D: BSDF direction */
#define RG_SAMPLE_SLOT_RR 3u           /* 1D: Russian roulette */

/* Direction numbers, RG_SOBOL_BITS per dimension, bit 0 (the sample index's
 * lowest bit) first. Dimension 0 is the van der Corput sequence. Program-scope
 * __constant on the device; an internal-linkage const table on the host, so
 * the header can be included by several translation units. */
static RG_CONSTANT const rg_uint rg_sobol_directions[RG_SOBOL_DIMS * RG_SOBOL_BITS] = {
    /* dimension 0 */
    0x80000000u, 0x40000000u, 0x20000000u, 0x10000000u,
    0x08000000u, 0x04000000u, 0x02000000u, 0x01000000u,
    0x00800000u, 0x00400000u, 0x00200000u, 0x00100000u,
    0x00080000u, 0x00040000u, 0x00020000u, 0x00010000u,
    0x00008000u, 0x00004000u, 0x00002000u, 0x00001000u,
    0x00000800u, 0x00000400u, 0x00000200u, 0x00000100u,
    0x00000080u, 0x00000040u, 0x00000020u, 0x00000010u,
    0x00000008u, 0x00000004u, 0x00000002u, 0x00000001u,
    /* dimension 1 */
    0x80000000u, 0xc0000000u, 0xa0000000u, 0xf0000000u,
    0x88000000u, 0xcc000000u, 0xaa000000u, 0xff000000u,
    0x80800000u, 0xc0c00000u, 0xa0a00000u, 0xf0f00000u,
    0x88880000u, 0xcccc0000u, 0xaaaa0000u, 0xffff0000u,
    0x80008000u, 0xc000c000u, 0xa000a000u, 0xf000f000u,
    0x88008800u, 0xcc00cc00u, 0xaa00aa00u, 0xff00ff00u,
    0x80808080u, 0xc0c0c0c0u, 0xa0a0a0a0u, 0xf0f0f0f0u,
    0x88888888u, 0xccccccccu, 0xaaaaaaaau, 0xffffffffu,
    /* dimension 2 */
    0x80000000u, 0xc0000000u, 0x60000000u, 0x90000000u,
    0xe8000000u, 0x5c000000u, 0x8e000000u, 0xc5000000u,
    0x68800000u, 0x9cc00000u, 0xee600000u, 0x55900000u,
    0x80680000u, 0xc09c0000u, 0x60ee0000u, 0x90550000u,
    0xe8808000u, 0x5cc0c000u, 0x8e606000u, 0xc5909000u,
    0x6868e800u, 0x9c9c5c00u, 0xeeee8e00u, 0x5555c500u,
    0x8000e880u, 0xc0005cc0u, 0x60008e60u, 0x9000c590u,
    0xe8006868u, 0x5c009c9cu, 0x8e00eeeeu, 0xc5005555u,
    /* dimension 3 */
    0x80000000u, 0xc0000000u, 0x20000000u, 0x50000000u,
    0xf8000000u, 0x74000000u, 0xa2000000u, 0x93000000u,
    0xd8800000u, 0x25400000u, 0x59e00000u, 0xe6d00000u,
    0x78080000u, 0xb40c0000u, 0x82020000u, 0xc3050000u,
    0x208f8000u, 0x51474000u, 0xfbea2000u, 0x75d93000u,
    0xa0858800u, 0x914e5400u, 0xdbe79e00u, 0x25db6d00u,
    0x58800080u, 0xe54000c0u, 0x79e00020u, 0xb6d00050u,
    0x800800f8u, 0xc00c0074u, 0x200200a2u, 0x50050093u,
    /* dimension 4 */
    0x80000000u, 0x40000000u, 0x20000000u, 0xb0000000u,
    0xf8000000u, 0xdc000000u, 0x7a000000u, 0x9d000000u,
    0x5a800000u, 0x2fc00000u, 0xa1600000u, 0xf0b00000u,
    0xda880000u, 0x6fc40000u, 0x81620000u, 0x40bb0000u,
    0x22878000u, 0xb3c9c000u, 0xfb65a000u, 0xddb2d000u,
    0x78022800u, 0x9c0b3c00u, 0x5a0fb600u, 0x2d0ddb00u,
    0xa2878080u, 0xf3c9c040u, 0xdb65a020u, 0x6db2d0b0u,
    0x800228f8u, 0x400b3cdcu, 0x200fb67au, 0xb00ddb9du,
    /* dimension 5 */
    0x80000000u, 0x40000000u, 0x60000000u, 0x30000000u,
    0xc8000000u, 0x24000000u, 0x56000000u, 0xfb000000u,
    0xe0800000u, 0x70400000u, 0xa8600000u, 0x14300000u,
    0x9ec80000u, 0xdf240000u, 0xb6d60000u, 0x8bbb0000u,
    0x48008000u, 0x64004000u, 0x36006000u, 0xcb003000u,
    0x2880c800u, 0x54402400u, 0xfe605600u, 0xef30fb00u,
    0x7e48e080u, 0xaf647040u, 0x1eb6a860u, 0x9f8b1430u,
    0xd6c81ec8u, 0xbb249f24u, 0x80d6d6d6u, 0x40bbbbbbu,
    /* dimension 6 */
    0x80000000u, 0xc0000000u, 0xa0000000u, 0xd0000000u,
    0x58000000u, 0x94000000u, 0x3e000000u, 0xe3000000u,
    0xbe800000u, 0x23c00000u, 0x1e200000u, 0xf3100000u,
    0x46780000u, 0x67840000u, 0x78460000u, 0x84670000u,
    0xc6788000u, 0xa784c000u, 0xd846a000u, 0x5467d000u,
    0x9e78d800u, 0x33845400u, 0xe6469e00u, 0xb7673300u,
    0x20f86680u, 0x104477c0u, 0xf8668020u, 0x4477c010u,
    0x668020f8u, 0x77c01044u, 0x8020f866u, 0xc0104477u,
    /* dimension 7 */
    0x80000000u, 0x40000000u, 0xa0000000u, 0x50000000u,
    0x88000000u, 0x24000000u, 0x12000000u, 0x2d000000u,
    0x76800000u, 0x9e400000u, 0x08200000u, 0x64100000u,
    0xb2280000u, 0x7d140000u, 0xfea20000u, 0xba490000u,
    0x1a248000u, 0x491b4000u, 0xc4b5a000u, 0xe3739000u,
    0xf6800800u, 0xde400400u, 0xa8200a00u, 0x34100500u,
    0x3a280880u, 0x59140240u, 0xeca20120u, 0x974902d0u,
    0x6ca48768u, 0xd75b49e4u, 0xcc95a082u, 0x87639641u
};

/* Integer hash (Wellons' "lowbias32"): a bijection of 32-bit integers with
 * good avalanche. */
RG_INLINE rg_uint rg_hash_lowbias(rg_uint x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

/* Derives an independent seed from a seed and a value. */
RG_INLINE rg_uint rg_hash_combine(rg_uint seed, rg_uint v) {
  return rg_hash_lowbias(seed ^ (v + 0x9e3779b9u + (seed << 6) + (seed >> 2)));
}


/* Laine-Karras style permutation: adds, multiplications by odd constants and
 * x ^= x * even only carry information from lower bits to higher ones, so bit
 * i of the result depends on bits 0..i of the input (and the seed). Applied
 * to a bit-reversed coordinate this is a nested uniform Owen scramble. */
RG_INLINE rg_uint rg_laine_karras_permutation(rg_uint x, rg_uint seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

/* Nested uniform Owen scramble of a 32-bit fixed-point coordinate in [0, 1):
 * bit k (from the top) is flipped according to a hash of the bits above it. */
RG_INLINE rg_uint rg_nested_uniform_scramble(rg_uint x, rg_uint seed) {
  x = rg_reverse_bits(x);
  x = rg_laine_karras_permutation(x, seed);
  return rg_reverse_bits(x);
}

/* Unscrambled Sobol coordinate as 32-bit fixed point (value / 2^32).
 * Dimensions at or above RG_SOBOL_DIMS wrap around. */
RG_INLINE rg_uint rg_sobol_bits(rg_uint index, rg_uint dim) {
  const rg_uint base = (dim % RG_SOBOL_DIMS) * RG_SOBOL_BITS;
  rg_uint x = 0u;
  for (rg_uint bit = 0u; bit < RG_SOBOL_BITS && index != 0u; ++bit) {
    x ^= (0u - (index & 1u)) & rg_sobol_directions[base + bit];
    index >>= 1;
  }
  return x;
}

/* 32-bit fixed point to a float in [0, 1): never 1, also for 0xffffffff
 * (which rounds to 2^32 before the scale). */
RG_INLINE float rg_bits_to_unit_float(rg_uint x) {
  return rg_fmin((float)x * 0x1p-32f, RG_ONE_MINUS_EPSILON);
}

/* Owen-scrambled Sobol coordinate (fixed point); the scramble seed is derived
 * from `seed` and `dim`, so dimensions are scrambled independently. The index
 * is not shuffled. */
RG_INLINE rg_uint rg_sobol_scrambled_bits(rg_uint index, rg_uint dim, rg_uint seed) {
  return rg_nested_uniform_scramble(rg_sobol_bits(index, dim), rg_hash_combine(seed, dim));
}

/* Owen-scrambled Sobol point `index`, dimension `dim` (< RG_SOBOL_DIMS), in
 * [0, 1). */
RG_INLINE float rg_sobol_sample(rg_uint index, rg_uint dim, rg_uint seed) {
  return rg_bits_to_unit_float(rg_sobol_scrambled_bits(index, dim, seed));
}

/* Seed of one dimension index of one pixel. */
RG_INLINE rg_uint rg_sample_dimension_seed(rg_uint pixel_seed, rg_uint dimension) {
  return rg_hash_combine(pixel_seed, rg_hash_lowbias(dimension ^ 0x5bd1e995u));
}

/* Shuffled, scrambled 2D sample (fixed point): sample `sample_index` of the
 * pixel's sequence for `dimension_pair`. The index shuffle is shared by u and
 * v (so the pair stays a (0,2)-sequence); the scrambles are not. */
RG_INLINE void rg_sample_2d_bits(rg_uint pixel_seed, rg_uint sample_index, rg_uint dimension_pair,
                                 rg_uint* u, rg_uint* v) {
  const rg_uint seed = rg_sample_dimension_seed(pixel_seed, dimension_pair);
  const rg_uint index = rg_nested_uniform_scramble(sample_index, rg_hash_combine(seed, 0x2u));
  *u = rg_sobol_scrambled_bits(index, 0u, seed);
  *v = rg_sobol_scrambled_bits(index, 1u, seed);
}

RG_INLINE void rg_sample_2d(rg_uint pixel_seed, rg_uint sample_index, rg_uint dimension_pair,
                            float* u, float* v) {
  rg_uint bu, bv;
  rg_sample_2d_bits(pixel_seed, sample_index, dimension_pair, &bu, &bv);
  *u = rg_bits_to_unit_float(bu);
  *v = rg_bits_to_unit_float(bv);
}

/* Shuffled, scrambled 1D sample (scrambled van der Corput: the first 2^k
 * samples fall one in each interval of length 2^-k). */
RG_INLINE rg_uint rg_sample_1d_bits(rg_uint pixel_seed, rg_uint sample_index, rg_uint dimension) {
  /* Seeds of their own: the 1D sample of an index is not the 2D one's u. */
  const rg_uint seed = rg_hash_combine(rg_sample_dimension_seed(pixel_seed, dimension), 0x1du);
  const rg_uint index = rg_nested_uniform_scramble(sample_index, rg_hash_combine(seed, 0x2u));
  return rg_sobol_scrambled_bits(index, 0u, seed);
}

RG_INLINE float rg_sample_1d(rg_uint pixel_seed, rg_uint sample_index, rg_uint dimension) {
  return rg_bits_to_unit_float(rg_sample_1d_bits(pixel_seed, sample_index, dimension));
}

/* Dimension index of a slot (RG_SAMPLE_SLOT_*) of a bounce (0 = the camera
 * ray's first hit). */
RG_INLINE rg_uint rg_sample_bounce_dimension(rg_uint bounce, rg_uint slot) {
  return RG_SAMPLE_DIM_BOUNCE_BASE + bounce * RG_SAMPLE_DIMS_PER_BOUNCE + slot;
}

/* Per-pixel seed from the pixel coordinates and a frame/pass seed. */
RG_INLINE rg_uint rg_pixel_seed(rg_uint x, rg_uint y, rg_uint frame_seed) {
  return rg_hash_combine(rg_hash_combine(frame_seed, x), y);
}

#endif /* RG_SAMPLER_H */
