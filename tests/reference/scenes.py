# SPDX-License-Identifier: LGPL-3.0-or-later
"""Reference scenes, defined once, renderer-neutral (docs/REFERENCE.md).

Each scene is plain data: triangle meshes (explicit vertex and index lists, made by the small
generators below so that RenderGirl and Mitsuba see the very same triangles), materials,
lights (emissive meshes and a constant environment), a camera per RenderGirl's contract, the
image size, the pixel filter and the path depth. export.py writes a scene as OBJ/MTL(+JSON) for
RenderGirl; mitsuba_render.py builds the same scene as a Mitsuba 3 dictionary.

Conventions (both renderers must honour them; docs/REFERENCE.md says how Mitsuba is made to):
  * Units are arbitrary; right-handed world; y is up in every scene here.
  * Triangles are flat: no vertex normals, the shading normal is the geometric normal
    n = normalize((v1 - v0) x (v2 - v0)). Tessellations are stated per shape.
  * Opaque surfaces (diffuse, metal) are two-sided: the side facing the incoming ray is the
    front. Dielectrics use the normal to tell outside (the side n points to) from inside.
  * Emission is one-sided: a triangle emits `emission` (radiance, W/(m^2 sr) per channel) on
    the side its normal points to, nothing on the other side.
  * Materials (the "PBR metallic-roughness" set):
      transmission == 0, metallic == 0: Lambertian diffuse, albedo base_color (no specular
          layer; roughness is not used).
      metallic == 1: GGX microfacet conductor, alpha = roughness**2 (roughness is the
          "perceptual" roughness of glTF / MTL's Pr), Smith separable shadowing
          G = G1(wi) G1(wo), Schlick Fresnel with F0 = base_color:
          F = F0 + (1 - F0) (1 - |wi.h|)^5. roughness == 0 is a perfect mirror with the same
          Schlick term.
      transmission == 1: smooth dielectric (roughness 0), index `ior` inside, 1.0 outside,
          exact unpolarised Fresnel, no absorption (base_color is white).
  * The camera: pinhole at `position` looking at `target`, `up` fixes the roll, vertical field
    of view `fov_y_deg`; pixel (x, y) with y = 0 the top row; right = normalize(forward x up)
    points to increasing x; a sample at (x+u, y+v), u, v in [0,1), goes through its pixel only
    (box filter of one pixel). Output: linear RGB radiance.
  * Path depth: `max_bounces` scattering events (a delta dielectric event counts as one), so
    an emitter seen after k bounces counts while k <= max_bounces. Mitsuba's max_depth is
    max_bounces + 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]


@dataclass
class Material:
    name: str
    base_color: Vec3 = (0.8, 0.8, 0.8)
    roughness: float = 1.0      # perceptual roughness; GGX alpha = roughness ** 2
    metallic: float = 0.0       # 0 or 1 here
    ior: float = 1.5            # used when transmission == 1
    transmission: float = 0.0   # 0 or 1 here
    emission: Vec3 = (0.0, 0.0, 0.0)  # radiance, front side only

    @property
    def kind(self) -> str:
        if self.transmission > 0.0:
            return "dielectric"
        if self.metallic > 0.0:
            return "metal"
        return "diffuse"

    @property
    def emissive(self) -> bool:
        return max(self.emission) > 0.0


@dataclass
class Mesh:
    name: str
    material: str
    positions: list[Vec3]
    triangles: list[tuple[int, int, int]]
    note: str = ""  # how it was generated (tessellation)


@dataclass
class Camera:
    position: Vec3
    target: Vec3
    up: Vec3
    fov_y_deg: float


@dataclass
class Scene:
    name: str
    description: str
    width: int
    height: int
    camera: Camera
    materials: dict[str, Material]
    meshes: list[Mesh]
    environment: Vec3 | None = None  # constant radiance from every direction, or None (black)
    max_bounces: int = 32
    pixel_filter: str = "box"        # one-pixel box: a sample counts for its own pixel only
    reference_spp: int = 1024        # spp of each of the two cached Mitsuba runs
    notes: list[str] = field(default_factory=list)

    def triangle_count(self) -> int:
        return sum(len(m.triangles) for m in self.meshes)


# ---------------------------------------------------------------------------------------------
# Shape generators. Winding is counter-clockwise seen from the side the normal points to.

def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _scale(a: Vec3, s: float) -> Vec3:
    return (a[0] * s, a[1] * s, a[2] * s)


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _normalize(a: Vec3) -> Vec3:
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def quad(name: str, material: str, p0: Vec3, p1: Vec3, p2: Vec3, p3: Vec3) -> Mesh:
    """Two triangles (p0 p1 p2) and (p0 p2 p3); normal (p1 - p0) x (p2 - p0)."""
    return Mesh(name, material, [p0, p1, p2, p3], [(0, 1, 2), (0, 2, 3)], "quad, 2 triangles")


def oriented_quad(name: str, material: str, center: Vec3, normal: Vec3, up_hint: Vec3,
                  width: float, height: float) -> Mesh:
    """A width x height rectangle centred on `center` facing `normal`; its `height` side lies
    along up_hint projected into the plane."""
    n = _normalize(normal)
    v = _sub(up_hint, _scale(n, _dot(up_hint, n)))
    v = _normalize(v)
    u = _cross(v, n)  # u x v = n
    hu, hv = _scale(u, width / 2), _scale(v, height / 2)
    c = center
    p0 = _sub(_sub(c, hu), hv)
    p1 = _sub(_add(c, hu), hv)
    p2 = _add(_add(c, hu), hv)
    p3 = _add(_sub(c, hu), hv)
    m = quad(name, material, p0, p1, p2, p3)
    return m


def uv_sphere(name: str, material: str, center: Vec3, radius: float,
              segments: int = 48, rings: int = 24) -> Mesh:
    """Latitude-longitude sphere, outward normals. Vertices at the two poles and on
    rings-1 latitude circles of `segments` points each (theta = pi k / rings from +y,
    phi = 2 pi j / segments from +x towards -z); triangle fans at the poles, two triangles per
    cell elsewhere: 2 * segments * (rings - 1) triangles."""
    cx, cy, cz = center
    pos: list[Vec3] = [(cx, cy + radius, cz)]
    for k in range(1, rings):
        th = math.pi * k / rings
        for j in range(segments):
            ph = 2.0 * math.pi * j / segments
            pos.append((cx + radius * math.sin(th) * math.cos(ph),
                        cy + radius * math.cos(th),
                        cz - radius * math.sin(th) * math.sin(ph)))
    pos.append((cx, cy - radius, cz))
    south = len(pos) - 1

    def ring(k: int, j: int) -> int:  # k = 1 .. rings-1
        return 1 + (k - 1) * segments + (j % segments)

    tris = []
    for j in range(segments):
        tris.append((0, ring(1, j), ring(1, j + 1)))
    for k in range(1, rings - 1):
        for j in range(segments):
            a, b = ring(k, j), ring(k, j + 1)
            c, d = ring(k + 1, j), ring(k + 1, j + 1)
            tris.append((a, c, d))
            tris.append((a, d, b))
    for j in range(segments):
        tris.append((south, ring(rings - 1, j + 1), ring(rings - 1, j)))
    m = Mesh(name, material, pos, tris,
             f"UV sphere r={radius}, {segments} segments x {rings} rings, {len(tris)} triangles")
    # Outward winding check (cheap, catches generator edits).
    a, b, c = (pos[i] for i in tris[len(tris) // 2])
    n = _cross(_sub(b, a), _sub(c, a))
    assert _dot(n, _sub(a, center)) > 0.0, "uv_sphere winding is not outward"
    return m


def block(name: str, material: str, base: list[Vec3], top_y: float) -> Mesh:
    """A prism over a convex base polygon (its points on one y) up to y = top_y: the top and
    the sides (the bottom is left out; it sits on a floor). Each triangle is wound so that its
    normal points away from the prism's centre (outwards)."""
    n = len(base)
    y0 = base[0][1]
    pos = [(x, y0, z) for (x, _, z) in base] + [(x, top_y, z) for (x, _, z) in base]
    tris = [(n, n + i, n + i + 1) for i in range(1, n - 1)]  # top fan
    for i in range(n):
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i)]
    centre = tuple(sum(p[k] for p in pos) / len(pos) for k in range(3))
    out = []
    for t in tris:
        a, b, c = (pos[i] for i in t)
        nrm = _cross(_sub(b, a), _sub(c, a))
        mid = tuple((a[k] + b[k] + c[k]) / 3 for k in range(3))
        out.append(t if _dot(nrm, _sub(mid, centre)) > 0.0 else (t[0], t[2], t[1]))
    return Mesh(name, material, pos, out, f"prism over {n} base points, {len(out)} triangles")


def checker_plane(name: str, mat_a: str, mat_b: str, x0: float, x1: float, z0: float, z1: float,
                  y: float, n: int) -> list[Mesh]:
    """An n x n checkerboard of quads on y = const facing +y, two meshes (one per material)."""
    meshes = {mat_a: Mesh(f"{name}_a", mat_a, [], []), mat_b: Mesh(f"{name}_b", mat_b, [], [])}
    for i in range(n):
        for k in range(n):
            m = meshes[mat_a if (i + k) % 2 == 0 else mat_b]
            xa, xb = x0 + (x1 - x0) * i / n, x0 + (x1 - x0) * (i + 1) / n
            za, zb = z0 + (z1 - z0) * k / n, z0 + (z1 - z0) * (k + 1) / n
            base = len(m.positions)
            # Normal +y: (p1 - p0) x (p2 - p0) with p0=(xa,za) p1=(xa,zb) p2=(xb,zb).
            m.positions += [(xa, y, za), (xa, y, zb), (xb, y, zb), (xb, y, za)]
            m.triangles += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    for m in meshes.values():
        m.note = f"{n}x{n} checker cells, {len(m.triangles)} triangles"
    return list(meshes.values())


# ---------------------------------------------------------------------------------------------
# The scenes.

def cornell_emissive() -> Scene:
    """The classic Cornell box (Cornell's measured geometry, in units of 100 mm), its 5 walls
    and 2 blocks diffuse with albedos below 1, lit only by the emissive ceiling quad."""
    s = 0.01
    P = lambda x, y, z: (x * s, y * s, z * s)  # noqa: E731
    mats = {
        "white": Material("white", (0.73, 0.73, 0.73)),
        "red": Material("red", (0.63, 0.065, 0.05)),
        "green": Material("green", (0.14, 0.45, 0.091)),
        "light": Material("light", (0.0, 0.0, 0.0), emission=(17.0, 12.0, 4.0)),
    }
    meshes = [
        # Normals point into the box (not needed: two-sided), kept tidy anyway.
        quad("floor", "white", P(552.8, 0, 0), P(0, 0, 0), P(0, 0, 559.2), P(549.6, 0, 559.2)),
        quad("ceiling", "white", P(556, 548.8, 0), P(556, 548.8, 559.2), P(0, 548.8, 559.2),
             P(0, 548.8, 0)),
        quad("back_wall", "white", P(549.6, 0, 559.2), P(0, 0, 559.2), P(0, 548.8, 559.2),
             P(556, 548.8, 559.2)),
        quad("green_wall", "green", P(0, 0, 559.2), P(0, 0, 0), P(0, 548.8, 0), P(0, 548.8, 559.2)),
        quad("red_wall", "red", P(552.8, 0, 0), P(549.6, 0, 559.2), P(556, 548.8, 559.2),
             P(556, 548.8, 0)),
        # The light, 0.8 mm under the ceiling, emitting downwards (normal -y).
        quad("light", "light", P(343, 548.0, 227), P(343, 548.0, 332), P(213, 548.0, 332),
             P(213, 548.0, 227)),
        block("short_block", "white",
              [P(130, 0, 65), P(82, 0, 225), P(240, 0, 272), P(290, 0, 114)], 165 * s),
        block("tall_block", "white",
              [P(423, 0, 247), P(265, 0, 296), P(314, 0, 456), P(472, 0, 406)], 330 * s),
    ]
    assert _cross(_sub(meshes[5].positions[1], meshes[5].positions[0]),
                  _sub(meshes[5].positions[2], meshes[5].positions[0]))[1] < 0, "light must face down"
    return Scene(
        "cornell_emissive",
        "Cornell box, 5 diffuse walls and 2 blocks (albedos <= 0.73), lit only by the emissive "
        "ceiling quad (radiance 17, 12, 4); the front is open, the world is black.",
        64, 64,
        Camera(P(278, 273, -800), P(278, 273, 0), (0.0, 1.0, 0.0), 39.3077),
        mats, meshes, environment=None, max_bounces=32, reference_spp=4096)


def furnace_diffuse() -> Scene:
    """A diffuse sphere of albedo 0.8 under a uniform white environment of radiance 1. A convex
    shape does not see itself, so every pixel that sees only the sphere is exactly 0.8 and every
    pixel that sees only the environment is exactly 1 (a unit check)."""
    mats = {"grey": Material("grey", (0.8, 0.8, 0.8))}
    meshes = [uv_sphere("sphere", "grey", (0.0, 0.0, 0.0), 1.0, 48, 24)]
    return Scene(
        "furnace_diffuse",
        "Diffuse sphere (albedo 0.8, 48x24 UV sphere) under a constant environment of radiance 1: "
        "sphere pixels 0.8, background 1, exactly.",
        64, 64,
        Camera((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40.0),
        mats, meshes, environment=(1.0, 1.0, 1.0), max_bounces=32, reference_spp=4096)


def veach_mis() -> Scene:
    """Veach's multiple-importance-sampling scene (Veach 1997, fig. 9.2) rebuilt: four metal
    plates of increasing roughness, tilted so that each mirrors the row of four sphere lights
    towards the camera; the lights have radii 0.03 .. 0.9 and radiances in inverse proportion
    to their areas (equal power). A dark diffuse floor and back wall catch the rest."""
    cam = Camera((0.0, 2.0, 15.0), (0.0, -2.0, 2.5), (0.0, 1.0, 0.0), 28.0)
    # Perceptual roughness (alpha = r^2 = 0.0025, 0.01, 0.04, 0.09): from nearly sharp
    # reflections, where light sampling fails on the small lights, to glossy, where BSDF
    # sampling fails on the big ones.
    roughness = [0.05, 0.1, 0.2, 0.3]
    mats = {f"plate{i}": Material(f"plate{i}", (0.85, 0.85, 0.85), roughness=r, metallic=1.0)
            for i, r in enumerate(roughness)}
    mats["backdrop"] = Material("backdrop", (0.25, 0.25, 0.25))
    radii = [0.03, 0.1, 0.3, 0.9]
    tints = [(1.0, 0.55, 0.35), (0.9, 0.9, 0.35), (0.4, 0.95, 0.45), (0.4, 0.55, 1.0)]
    base_radiance = 4.0  # of the biggest light; the others scale with (0.9 / r)^2
    light_y, light_z = 0.0, 0.0
    xs = [-3.75, -1.25, 1.25, 3.75]
    meshes: list[Mesh] = []
    for i, (r, x, t) in enumerate(zip(radii, xs, tints)):
        L = base_radiance * (radii[-1] / r) ** 2
        mats[f"light{i}"] = Material(f"light{i}", (0.0, 0.0, 0.0),
                                     emission=(L * t[0], L * t[1], L * t[2]))
        meshes.append(uv_sphere(f"light{i}", f"light{i}", (x, light_y, light_z), r, 24, 12))
    # Plates: 9 wide (x), 1.0 deep, centres stepping away from the camera and up; each normal
    # is the half vector between the directions to the camera and to the light row.
    centres = [(0.0, -2.7, 4.2), (0.0, -2.35, 3.0), (0.0, -1.95, 1.85), (0.0, -1.45, 0.75)]
    for i, c in enumerate(centres):
        to_cam = _normalize(_sub(cam.position, c))
        to_light = _normalize(_sub((0.0, light_y, light_z), c))
        n = _normalize(_add(to_cam, to_light))
        meshes.append(oriented_quad(f"plate{i}", f"plate{i}", c, n, (0.0, 0.0, -1.0), 9.0, 1.0))
    meshes.append(quad("floor", "backdrop", (-20, -4, 20), (20, -4, 20), (20, -4, -6), (-20, -4, -6)))
    meshes.append(quad("back_wall", "backdrop", (-20, -4, -6), (20, -4, -6), (20, 12, -6),
                       (-20, 12, -6)))
    return Scene(
        "veach_mis",
        "Veach MIS scene: 4 metal plates (GGX, roughness 0.05/0.1/0.2/0.3, i.e. alpha "
        "0.0025/0.01/0.04/0.09, Schlick F0 0.85) mirroring 4 sphere lights (radius 0.03/0.1/0.3/0.9, "
        "equal power, tinted), dark diffuse floor and back wall.",
        96, 72, cam, mats, meshes, environment=None, max_bounces=32, reference_spp=4096)


def metal_spheres() -> Scene:
    """A smooth (mirror, roughness 0) gold sphere and a rough (roughness 0.35) silver sphere
    on a diffuse floor before a diffuse back wall, lit by one square area light above."""
    mats = {
        "floor": Material("floor", (0.5, 0.5, 0.5)),
        "wall": Material("wall", (0.35, 0.45, 0.6)),
        "gold": Material("gold", (1.0, 0.78, 0.34), roughness=0.0, metallic=1.0),
        "silver": Material("silver", (0.91, 0.92, 0.92), roughness=0.35, metallic=1.0),
        "light": Material("light", (0.0, 0.0, 0.0), emission=(5.0, 5.0, 5.0)),
    }
    meshes = [
        quad("floor", "floor", (-3, 0, 3), (3, 0, 3), (3, 0, -1.5), (-3, 0, -1.5)),
        quad("back_wall", "wall", (-3, 0, -1.5), (3, 0, -1.5), (3, 3, -1.5), (-3, 3, -1.5)),
        uv_sphere("smooth_sphere", "gold", (-0.6, 0.5, 0.0), 0.5, 48, 24),
        uv_sphere("rough_sphere", "silver", (0.6, 0.5, 0.0), 0.5, 48, 24),
        # 1.6 x 1.6 light at y = 2.5, normal -y: (p1-p0) x (p2-p0) with the points below.
        quad("light", "light", (-0.8, 2.5, -0.8), (0.8, 2.5, -0.8), (0.8, 2.5, 0.8), (-0.8, 2.5, 0.8)),
    ]
    return Scene(
        "metal_spheres",
        "Smooth gold (mirror, Schlick F0 1/0.78/0.34) and rough silver (roughness 0.35) spheres "
        "on a grey floor before a blue-grey wall, one 1.6x1.6 area light (radiance 5) above.",
        96, 72,
        Camera((0.0, 1.1, 3.4), (0.0, 0.45, 0.0), (0.0, 1.0, 0.0), 35.0),
        mats, meshes, environment=None, max_bounces=32, reference_spp=4096)


def glass_sphere() -> Scene:
    """A smooth glass sphere (IOR 1.5) on a diffuse checkerboard before a diffuse wall, lit by a
    square area light above and to the left (caustic on the floor)."""
    mats = {
        "glass": Material("glass", (1.0, 1.0, 1.0), roughness=0.0, ior=1.5, transmission=1.0),
        "tile_light": Material("tile_light", (0.7, 0.7, 0.65)),
        "tile_dark": Material("tile_dark", (0.15, 0.2, 0.35)),
        "wall": Material("wall", (0.6, 0.4, 0.3)),
        "light": Material("light", (0.0, 0.0, 0.0), emission=(8.0, 8.0, 8.0)),
    }
    meshes = checker_plane("floor", "tile_light", "tile_dark", -3.0, 3.0, -1.5, 3.0, 0.0, 8)
    meshes += [
        quad("back_wall", "wall", (-3, 0, -1.5), (3, 0, -1.5), (3, 3, -1.5), (-3, 3, -1.5)),
        uv_sphere("glass_sphere", "glass", (0.0, 0.5, 0.3), 0.5, 64, 32),
    ]
    light = oriented_quad("light", "light", (-1.2, 2.6, 0.8), _normalize((0.45, -1.0, -0.2)),
                          (0.0, 0.0, -1.0), 1.2, 1.2)
    meshes.append(light)
    return Scene(
        "glass_sphere",
        "Smooth glass sphere (IOR 1.5, 64x32 UV sphere, flat facets) on an 8x8 diffuse checkerboard "
        "before a diffuse wall, a 1.2x1.2 area light (radiance 8) above left.",
        96, 72,
        Camera((0.0, 1.2, 3.6), (0.0, 0.4, 0.0), (0.0, 1.0, 0.0), 35.0),
        mats, meshes, environment=None, max_bounces=32, reference_spp=4096)


def orientation_check() -> Scene:
    """Not a reference: a small emissive quad at one known pixel (top-left) of a 16x12 image,
    facing the camera, for mitsuba_render.py --check-orientation."""
    cam = Camera((1.0, 2.0, 5.0), (0.0, 0.5, 0.0), (0.0, 1.0, 0.0), 50.0)
    w, h = 16, 12
    f = _normalize(_sub(cam.target, cam.position))
    r = _normalize(_cross(f, cam.up))
    u = _cross(r, f)
    th = math.tan(math.radians(cam.fov_y_deg) / 2)
    px, py = 2, 1  # the pixel that must light up
    ndc_x = (2 * (px + 0.5) / w - 1) * th * w / h
    ndc_y = (1 - 2 * (py + 0.5) / h) * th
    d = _normalize(_add(_add(f, _scale(r, ndc_x)), _scale(u, ndc_y)))
    dist = 3.0
    c = _add(cam.position, _scale(d, dist))
    size = 0.3 * dist * 2 * th / h  # 0.3 of a pixel: lands inside pixel (2, 1) only
    mats = {"marker": Material("marker", (0, 0, 0), emission=(1.0, 0.0, 0.0))}
    m = oriented_quad("marker", "marker", c, _scale(d, -1.0), u, size, size)
    return Scene("orientation_check", "marker at pixel (2, 1) of 16x12", w, h, cam, mats, [m],
                 environment=None, max_bounces=1, reference_spp=16,
                 notes=["expected_pixel=2,1"])


SCENES = {
    "cornell_emissive": cornell_emissive,
    "furnace_diffuse": furnace_diffuse,
    "veach_mis": veach_mis,
    "metal_spheres": metal_spheres,
    "glass_sphere": glass_sphere,
}


def get(name: str) -> Scene:
    if name == "orientation_check":
        return orientation_check()
    return SCENES[name]()


if __name__ == "__main__":
    for n in list(SCENES) + ["orientation_check"]:
        sc = get(n)
        print(f"{n}: {sc.width}x{sc.height}, {len(sc.meshes)} meshes, {sc.triangle_count()} triangles")
