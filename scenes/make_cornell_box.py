#!/usr/bin/env python3
"""Writes scenes/cornell-box.gltf: the classic Cornell box as one glTF 2.0 file, and
scenes/cornell-box-materials.gltf: the same box with glTF materials (GGX walls, a metal and a
glossy block, a checkerboard-textured floor), the benchmark of `pathlab bench`, and
scenes/cornell-box-lamp.gltf: the Lambertian box with a second, bright light hidden under a lamp
shade (a cap open at the bottom, standing on short gaps above the floor), the scene of
concentrated noise for adaptive sampling: light leaves the shade only through the gaps after a
bounce off the floor inside it, so the floor around the shade is lit by paths that BSDF sampling
finds rarely and light sampling never, while the rest of the box is lit smoothly by the ceiling
light; and scenes/cornell-box-dim-lamp.gltf: the same lamp in a dim room, the scene where that
noise is most concentrated: no blocks, the walls and ceiling at DIM_ALBEDO of their colours (the
floor and the shade keep the white), the ceiling light at DIM_CEILING of its radiance, so that
nearly every pixel is lit straight from the small ceiling light with little indirect light (a
relative variance per sample of about 0.01 in the median pixel, against 1.7 in the lamp box)
while the floor around the shade keeps the lamp's rare paths.

Python 3 standard library only. Run it from anywhere: `python3 scenes/make_cornell_box.py`.

Geometry follows the Cornell box data (https://www.graphics.cornell.edu/online/box/data.html)
with one scene unit per 100 mm, so the box spans x 0..5.56, y 0..5.488, z 0..5.592 (the walls
are made exactly rectangular; the blocks and the light keep their measured corners). +Y is up. The open side is z = 0 and the
camera stands at (2.78, 2.73, -8.0) looking along +Z (its node is turned 180 degrees about Y,
since glTF cameras look down their local -Z). From the camera the red wall (x = 5.56) is on the
left and the green wall (x = 0) on the right.

Emission convention (see src/scene/mod.rs): a triangle's front face is the side from which its
vertices run counter-clockwise; single-sided emitters emit from the front only. Every face here is
oriented explicitly: walls face the inside of the box, block faces face outwards, and the light
faces down. The script asserts each orientation before writing.

Albedos are the usual RGB stand-ins for the measured spectra; the light's radiance is
(17, 12, 4), written as emissiveFactor (1, 12/17, 4/17) times KHR_materials_emissive_strength 17.
"""

import base64
import json
import math
import os
import struct
import zlib

S = 0.01  # millimetres to scene units

# Box extents (rectangularised).
X1, Y1, Z1 = 556.0 * S, 548.8 * S, 559.2 * S
CENTRE = (X1 / 2, Y1 / 2, Z1 / 2)

# The light: a 130 x 105 mm square-ish patch 0.1 mm under the ceiling.
LIGHT_Y = 548.7 * S
LIGHT = [(343.0 * S, LIGHT_Y, 227.0 * S), (343.0 * S, LIGHT_Y, 332.0 * S),
         (213.0 * S, LIGHT_Y, 332.0 * S), (213.0 * S, LIGHT_Y, 227.0 * S)]

# Block footprints (x, z) from the Cornell data, and their heights.
SHORT_BLOCK = ([(130.0, 65.0), (82.0, 225.0), (240.0, 272.0), (290.0, 114.0)], 165.0)
TALL_BLOCK = ([(423.0, 247.0), (265.0, 296.0), (314.0, 456.0), (472.0, 406.0)], 330.0)

# The lamp variant: a shade over x 3.7..4.7, z 0.6..1.6 (front left as the camera sees it), its
# walls from y = LAMP_GAP to LAMP_TOP, and a downward-facing emitter just under its top.
LAMP_X, LAMP_Z, LAMP_GAP, LAMP_TOP = (3.7, 4.7), (0.6, 1.6), 0.08, 1.0
LAMP_LIGHT = [(4.05, 0.98, 0.95), (4.35, 0.98, 0.95), (4.35, 0.98, 1.25), (4.05, 0.98, 1.25)]
LAMP_RADIANCE = (60.0, 60.0, 60.0)

# The dim room of the lamp (cornell-box-dim-lamp.gltf): walls' and ceiling's albedo and the
# ceiling light's radiance as fractions of the box's.
DIM_ALBEDO, DIM_CEILING = 0.15, 0.3


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def normalise(a):
    n = math.sqrt(dot(a, a))
    return tuple(x / n for x in a)


def quad_normal(q):
    return normalise(cross(sub(q[1], q[0]), sub(q[2], q[0])))


def orient(quad, towards):
    """Returns the quad wound so that its front face normal has a positive dot with `towards`."""
    if dot(quad_normal(quad), towards) < 0:
        quad = [quad[0], quad[3], quad[2], quad[1]]
    assert dot(quad_normal(quad), towards) > 0
    return quad


def centroid(points):
    return tuple(sum(c) / len(points) for c in zip(*points))


def box_walls():
    """Floor, ceiling and back wall (white), left wall (red), right wall (green), facing in."""
    def inward(q):
        return orient(q, sub(CENTRE, centroid(q)))
    floor = inward([(0, 0, 0), (X1, 0, 0), (X1, 0, Z1), (0, 0, Z1)])
    ceiling = inward([(0, Y1, 0), (X1, Y1, 0), (X1, Y1, Z1), (0, Y1, Z1)])
    back = inward([(0, 0, Z1), (X1, 0, Z1), (X1, Y1, Z1), (0, Y1, Z1)])
    red = inward([(X1, 0, 0), (X1, 0, Z1), (X1, Y1, Z1), (X1, Y1, 0)])
    green = inward([(0, 0, 0), (0, 0, Z1), (0, Y1, Z1), (0, Y1, 0)])
    return [floor, ceiling, back], [red], [green]


def block(footprint, height):
    """The top and four sides of a block standing on the floor (its bottom is never seen)."""
    base = [(x * S, 0.0, z * S) for x, z in footprint]
    top = [(x * S, height * S, z * S) for x, z in footprint]
    return prism(base, top)


def prism(base, top):
    """The top and four sides between the quads `base` and `top` (no bottom), fronts outwards."""
    middle = centroid(base + top)

    def outward(q):
        return orient(q, sub(centroid(q), middle))
    faces = [outward(top)]
    for i in range(4):
        j = (i + 1) % 4
        faces.append(outward([base[i], base[j], top[j], top[i]]))
    return faces


class Builder:
    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def _view(self, payload, target):
        while len(self.data) % 4:
            self.data.append(0)
        self.views.append({"buffer": 0, "byteOffset": len(self.data),
                           "byteLength": len(payload), "target": target})
        self.data += payload
        return len(self.views) - 1

    def primitive(self, quads, material, uv_scale=None):
        """Flat-shaded quads: four vertices each (own normals), two triangles (0,1,2), (0,2,3).
        With `uv_scale`, TEXCOORD_0 runs from 0 to uv_scale along the quad's first two edges."""
        positions, normals, indices = [], [], []
        uvs = []
        for q in quads:
            uvs += [(0.0, 0.0), (uv_scale or 0.0, 0.0), (uv_scale or 0.0, uv_scale or 0.0),
                    (0.0, uv_scale or 0.0)]
            n = quad_normal(q)
            base = len(positions)
            positions += q
            normals += [n] * 4
            indices += [base, base + 1, base + 2, base, base + 2, base + 3]
        pos_bytes = b"".join(struct.pack("<3f", *p) for p in positions)
        nrm_bytes = b"".join(struct.pack("<3f", *n) for n in normals)
        idx_bytes = b"".join(struct.pack("<H", i) for i in indices)
        lo = [min(p[k] for p in positions) for k in range(3)]
        hi = [max(p[k] for p in positions) for k in range(3)]
        # min/max as the float32 values actually stored.
        f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]
        pos = self._accessor(self._view(pos_bytes, 34962), 5126, len(positions), "VEC3",
                             [f32(v) for v in lo], [f32(v) for v in hi])
        nrm = self._accessor(self._view(nrm_bytes, 34962), 5126, len(normals), "VEC3")
        idx = self._accessor(self._view(idx_bytes, 34963), 5123, len(indices), "SCALAR")
        attributes = {"POSITION": pos, "NORMAL": nrm}
        if uv_scale is not None:
            uv_bytes = b"".join(struct.pack("<2f", *t) for t in uvs)
            attributes["TEXCOORD_0"] = self._accessor(self._view(uv_bytes, 34962), 5126,
                                                      len(uvs), "VEC2")
        return {"attributes": attributes, "indices": idx, "material": material}

    def _accessor(self, view, component, count, kind, lo=None, hi=None):
        a = {"bufferView": view, "componentType": component, "count": count, "type": kind}
        if lo is not None:
            a["min"], a["max"] = lo, hi
        self.accessors.append(a)
        return len(self.accessors) - 1


def lamp_shade():
    """The shade's top and four sides (both faces of each reflect; fronts face outwards)."""
    (x0, x1), (z0, z1) = LAMP_X, LAMP_Z
    base = [(x0, LAMP_GAP, z0), (x1, LAMP_GAP, z0), (x1, LAMP_GAP, z1), (x0, LAMP_GAP, z1)]
    return prism(base, [(x, LAMP_TOP, z) for x, _, z in base])


def material(name, rgb, emission=None, metallic=0.0, roughness=1.0):
    m = {"name": name,
         "pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0],
                                  "metallicFactor": metallic, "roughnessFactor": roughness}}
    if emission is not None:
        peak = max(emission)
        m["emissiveFactor"] = [c / peak for c in emission]
        m["extensions"] = {"KHR_materials_emissive_strength": {"emissiveStrength": peak}}
    return m


def checker_png(size=64, cells=8):
    """An sRGB checkerboard PNG (RGB8) of `cells` × `cells` squares, light and dark grey."""
    rows = []
    for y in range(size):
        row = bytearray([0])  # filter type: none
        for x in range(size):
            light = ((x * cells // size) + (y * cells // size)) % 2 == 0
            row += bytes([200, 200, 200] if light else [60, 60, 60])
        rows.append(bytes(row))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b""))


def main():
    write(materials=False)
    write(materials=True)
    write(materials=False, lamp=True)
    write(materials=False, lamp=True, dim=True)


def write(materials, lamp=False, dim=False):
    white, red, green = box_walls()
    light = orient(LIGHT, (0.0, -1.0, 0.0))
    short_block = block(*SHORT_BLOCK)
    tall_block = block(*TALL_BLOCK)

    mats = [
        material("white", (0.725, 0.71, 0.68)),
        material("red", (0.63, 0.065, 0.05)),
        material("green", (0.14, 0.45, 0.091)),
        material("light", (0.78, 0.78, 0.78), emission=(17.0, 12.0, 4.0)),
    ]
    parts = [("walls", white, 0), ("red wall", red, 1), ("green wall", green, 2),
             ("light", [light], 3), ("short block", short_block, 0),
             ("tall block", tall_block, 0)]
    uv = {}
    if materials:
        # GGX walls (glossy dielectrics), a gold tall block, a glossy white short block and a
        # floor with an 8 × 8 checkerboard texture repeated 4 times across it.
        mats[0]["pbrMetallicRoughness"]["roughnessFactor"] = 0.35
        mats[1]["pbrMetallicRoughness"]["roughnessFactor"] = 0.35
        mats[2]["pbrMetallicRoughness"]["roughnessFactor"] = 0.35
        mats.append(material("gold", (1.0, 0.766, 0.336), metallic=1.0, roughness=0.25))
        mats.append(material("glossy white", (0.8, 0.8, 0.8), roughness=0.1))
        floor = material("floor", (1.0, 1.0, 1.0), roughness=0.5)
        floor["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
        mats.append(floor)
        floor_quad, ceiling_back = white[0], white[1:]
        parts = [("floor", [floor_quad], 6), ("walls", ceiling_back, 0), ("red wall", red, 1),
                 ("green wall", green, 2), ("light", [light], 3),
                 ("short block", short_block, 5), ("tall block", tall_block, 4)]
        uv = {"floor": 4.0}
    shade_material = 0
    if dim:
        # No blocks; dark walls and ceiling, a white floor and shade, a dimmer ceiling light.
        mats = [material(m["name"], [c * DIM_ALBEDO for c in
                                     m["pbrMetallicRoughness"]["baseColorFactor"][:3]])
                for m in mats[:3]]
        mats.append(material("light", (0.78, 0.78, 0.78),
                             emission=tuple(DIM_CEILING * c for c in (17.0, 12.0, 4.0))))
        mats.append(material("floor", (0.725, 0.71, 0.68)))
        floor_quad, ceiling_back = white[0], white[1:]
        parts = [("floor", [floor_quad], 4), ("walls", ceiling_back, 0), ("red wall", red, 1),
                 ("green wall", green, 2), ("light", [light], 3)]
        shade_material = 4
    if lamp:
        mats.append(material("lamp", (0.78, 0.78, 0.78), emission=LAMP_RADIANCE))
        parts += [("lamp shade", lamp_shade(), shade_material),
                  ("lamp light", [orient(LAMP_LIGHT, (0.0, -1.0, 0.0))], len(mats) - 1)]
    b = Builder()
    meshes = [{"name": name, "primitives": [b.primitive(quads, m, uv.get(name))]}
              for name, quads, m in parts]
    nodes = [{"name": name, "mesh": i} for i, (name, _, _) in enumerate(parts)]
    # Camera: 35 mm lens on a 25 mm film, as in the Cornell data; turned to look along +Z.
    yfov = 2.0 * math.atan(12.5 / 35.0)
    nodes.append({"name": "camera", "camera": 0, "translation": [2.78, 2.73, -8.0],
                  "rotation": [0.0, 1.0, 0.0, 0.0]})

    asset = {"version": "2.0", "generator": "pathlab scenes/make_cornell_box.py"}
    if not materials:
        # The laboratory's Cornell box is Lambertian, as the Cornell data measured it; glTF's
        # metallic-roughness BSDF would add a Fresnel-weighted glossy lobe to every wall.
        asset["extras"] = {"pathlab": {"bsdf": "lambert"}}
    doc = {
        "asset": asset,
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "Cornell box", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": mats,
        "cameras": [{"name": "camera", "type": "perspective",
                     "perspective": {"yfov": yfov, "aspectRatio": 1.0, "znear": 0.01}}],
        "buffers": [{"byteLength": len(b.data),
                     "uri": "data:application/octet-stream;base64,"
                            + base64.b64encode(bytes(b.data)).decode("ascii")}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    }
    if materials:
        doc["samplers"] = [{"magFilter": 9729, "minFilter": 9729, "wrapS": 10497,
                            "wrapT": 10497}]
        doc["images"] = [{"name": "checker", "uri": "data:image/png;base64,"
                          + base64.b64encode(checker_png()).decode("ascii")}]
        doc["textures"] = [{"sampler": 0, "source": 0}]
    name = ("cornell-box-materials.gltf" if materials
            else "cornell-box-dim-lamp.gltf" if dim
            else "cornell-box-lamp.gltf" if lamp else "cornell-box.gltf")
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), name)
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    triangles = 2 * sum(len(quads) for _, quads, _ in parts)
    print(f"wrote {out}: {triangles} triangles")


if __name__ == "__main__":
    main()
