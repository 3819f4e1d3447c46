#!/usr/bin/env python3
"""Writes the hand-made glTF fixtures of tests/scene_load.rs and tests/bad_input.rs.

Python 3 standard library only: `python3 tests/data/make_fixtures.py`. The outputs are committed;
rerunning the script reproduces them byte for byte.

fixtures/  well-formed files exercising one feature each (punctual lights, strips and fans,
           sparse accessors);
bad/       malformed files, each broken in exactly one way, named for what is wrong.
"""

import base64
import json
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
GOOD = os.path.join(HERE, "fixtures")
BAD = os.path.join(HERE, "bad")

FLOAT, UBYTE, USHORT, UINT = 5126, 5121, 5123, 5125


def f32s(values):
    return b"".join(struct.pack("<f", v) for v in values)


def data_uri(payload):
    return "data:application/octet-stream;base64," + base64.b64encode(payload).decode("ascii")


def write(folder, name, doc):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def write_bytes(folder, name, payload):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(payload)


class Doc:
    """A tiny glTF writer: one buffer, views and accessors appended as data is added."""

    def __init__(self):
        self.data = bytearray()
        self.doc = {"asset": {"version": "2.0", "generator": "pathlab tests/data/make_fixtures.py"},
                    "bufferViews": [], "accessors": [], "meshes": [], "nodes": [],
                    "scenes": [{"nodes": []}], "scene": 0}

    def view(self, payload):
        while len(self.data) % 4:
            self.data.append(0)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.data),
                                        "byteLength": len(payload)})
        self.data += payload
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, view, component, count, kind, **extra):
        a = {"componentType": component, "count": count, "type": kind}
        if view is not None:
            a["bufferView"] = view
        a.update(extra)
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def positions(self, points):
        flat = [c for p in points for c in p]
        lo = [min(p[k] for p in points) for k in range(3)]
        hi = [max(p[k] for p in points) for k in range(3)]
        return self.accessor(self.view(f32s(flat)), FLOAT, len(points), "VEC3", min=lo, max=hi)

    def indices(self, values, component=USHORT):
        fmt = {UBYTE: "<B", USHORT: "<H", UINT: "<I"}[component]
        payload = b"".join(struct.pack(fmt, v) for v in values)
        return self.accessor(self.view(payload), component, len(values), "SCALAR")

    def mesh(self, primitives, name=None):
        m = {"primitives": primitives}
        if name:
            m["name"] = name
        self.doc["meshes"].append(m)
        return len(self.doc["meshes"]) - 1

    def node(self, root=True, **fields):
        self.doc["nodes"].append(fields)
        i = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(i)
        return i

    def finish(self):
        self.doc["buffers"] = [{"byteLength": len(self.data), "uri": data_uri(bytes(self.data))}]
        return self.doc


def triangle_doc():
    """One indexed triangle on one node: the base that the bad files break."""
    d = Doc()
    pos = d.positions([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    idx = d.indices([0, 1, 2])
    d.node(mesh=d.mesh([{"attributes": {"POSITION": pos}, "indices": idx}]))
    return d


# ---------------------------------------------------------------------------------------------
# Well-formed fixtures
# ---------------------------------------------------------------------------------------------

def lights():
    """KHR_lights_punctual: a point, a spot and a directional light under a transformed parent.

    The parent "rig" is translated to (10, 0, 0), turned 90 degrees about +Y and scaled by 2.
    In world space (see tests/scene_load.rs): the point light is at (10, 4, 0); the spot light at
    (10, 0, -2) pointing down (-Y); the directional light points along -X.
    """
    d = triangle_doc()
    s = 0.5 ** 0.5
    d.doc["extensionsUsed"] = ["KHR_lights_punctual"]
    d.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"name": "bulb", "type": "point", "color": [1.0, 0.5, 0.25], "intensity": 100.0},
        {"name": "spot", "type": "spot", "intensity": 20.0, "range": 5.0,
         "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}},
        {"name": "sun", "type": "directional", "intensity": 3.0},
    ]}}
    point = d.node(root=False, name="point", translation=[0.0, 2.0, 0.0],
                   extensions={"KHR_lights_punctual": {"light": 0}})
    # Turned -90 degrees about +X: local -Z becomes -Y.
    spot = d.node(root=False, name="spot", translation=[1.0, 0.0, 0.0], rotation=[-s, 0.0, 0.0, s],
                  extensions={"KHR_lights_punctual": {"light": 1}})
    sun = d.node(root=False, name="sun", extensions={"KHR_lights_punctual": {"light": 2}})
    d.node(name="rig", translation=[10.0, 0.0, 0.0], rotation=[0.0, s, 0.0, s],
           scale=[2.0, 2.0, 2.0], children=[point, spot, sun])
    write(GOOD, "lights.gltf", d.finish())


def strips_and_fans():
    """A TRIANGLE_STRIP (non-indexed, 6 vertices) and a TRIANGLE_FAN (u8 indices, 6 vertices),
    both facing +Z, plus a POINTS and a LINES primitive (skipped with warnings) and a second
    mesh holding only points (a "no triangles" warning). 4 + 4 = 8 triangles."""
    d = Doc()
    strip = d.positions([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 2, 0), (1, 2, 0)])
    fan_points = [(3.0, 0.0, 0.0)] + [(3.0 + c, s, 0.0) for c, s in
                                      [(1, 0), (0.7, 0.7), (0, 1), (-0.7, 0.7), (-1, 0)]]
    fan = d.positions(fan_points)
    fan_idx = d.indices([0, 1, 2, 3, 4, 5], UBYTE)
    lines_idx = d.indices([0, 1, 1, 2])
    mesh = d.mesh([
        {"attributes": {"POSITION": strip}, "mode": 5},
        {"attributes": {"POSITION": fan}, "indices": fan_idx, "mode": 6},
        {"attributes": {"POSITION": strip}, "mode": 0},
        {"attributes": {"POSITION": strip}, "indices": lines_idx, "mode": 1},
    ], name="strips and fans")
    points_only = d.mesh([{"attributes": {"POSITION": strip}, "mode": 0}], name="just points")
    d.node(mesh=mesh)
    d.node(mesh=points_only)
    write(GOOD, "strips-fans.gltf", d.finish())


def sparse():
    """Sparse accessors: mesh 0's positions come from a buffer view with vertex 2 replaced by a
    sparse entry; mesh 1's positions have no buffer view (zeros) and two sparse entries.
    Both end up as the triangle (0,0,0), (1,0,0), (0,1,0); mesh 1's node is moved by +5 in Z."""
    d = Doc()
    base = d.view(f32s([0, 0, 0, 1, 0, 0, 9, 9, 9]))
    sparse_idx = d.view(struct.pack("<H", 2))
    sparse_val = d.view(f32s([0, 1, 0]))
    pos0 = d.accessor(base, FLOAT, 3, "VEC3", min=[0, 0, 0], max=[1, 1, 0],
                      sparse={"count": 1, "indices": {"bufferView": sparse_idx,
                                                      "componentType": USHORT},
                              "values": {"bufferView": sparse_val}})
    idx2 = d.view(bytes([1, 2, 0, 0]))
    val2 = d.view(f32s([1, 0, 0, 0, 1, 0]))
    pos1 = d.accessor(None, FLOAT, 3, "VEC3", min=[0, 0, 0], max=[1, 1, 0],
                      sparse={"count": 2, "indices": {"bufferView": idx2, "componentType": UBYTE},
                              "values": {"bufferView": val2}})
    d.node(mesh=d.mesh([{"attributes": {"POSITION": pos0}}]))
    d.node(mesh=d.mesh([{"attributes": {"POSITION": pos1}}]), translation=[0, 0, 5])
    write(GOOD, "sparse.gltf", d.finish())


# ---------------------------------------------------------------------------------------------
# Malformed files
# ---------------------------------------------------------------------------------------------

def bad_files():
    rng = random.Random(1234)
    noise = bytes(rng.randrange(256) for _ in range(256))
    write_bytes(BAD, "random-bytes.glb", b"\x89" + noise[1:])
    write_bytes(BAD, "not-gltf.json", b'{"name": "a JSON file that is not glTF", "values": [1, 2]}\n')

    d = triangle_doc().finish()
    d["asset"]["version"] = "1.0"
    write(BAD, "gltf-version-1.gltf", d)

    # GLB containers broken from the Box sample.
    with open(os.path.join(HERE, "Box", "glTF-Binary", "Box.glb"), "rb") as f:
        box = f.read()
    write_bytes(BAD, "truncated.glb", box[:1000])
    json_len = struct.unpack_from("<I", box, 12)[0]
    cut = 12 + 8 + json_len + 8 + 100  # inside the BIN chunk
    write_bytes(BAD, "truncated-chunk.glb", box[:8] + struct.pack("<I", cut) + box[12:cut])
    write_bytes(BAD, "glb-version-1.glb", box[:4] + struct.pack("<I", 1) + box[8:])
    write_bytes(BAD, "tiny.glb", b"glTF\x02\x00")

    d = triangle_doc().finish()
    d["buffers"][0]["uri"] = "no-such-buffer.bin"
    write(BAD, "missing-buffer.gltf", d)

    d = triangle_doc().finish()
    d["buffers"][0]["uri"] = "buffer%ZZ.bin"
    write(BAD, "bad-uri-escape.gltf", d)

    d = triangle_doc().finish()
    d["buffers"][0]["uri"] = "data:application/octet-stream;base64,AAAA!!!!"
    write(BAD, "bad-base64.gltf", d)

    d = triangle_doc().finish()
    d["buffers"][0]["byteLength"] += 400
    write(BAD, "short-buffer.gltf", d)

    d = triangle_doc().finish()
    d["bufferViews"][0]["byteLength"] = 4000
    write(BAD, "view-out-of-buffer.gltf", d)

    d = triangle_doc().finish()
    d["accessors"][0]["count"] = 100
    write(BAD, "accessor-out-of-bounds.gltf", d)

    d = triangle_doc().finish()
    d["accessors"][0]["count"] = 2 ** 31
    write(BAD, "huge-count.gltf", d)

    d = triangle_doc()
    idx = d.view(struct.pack("<H", 0))
    val = d.view(f32s([0, 0, 0]))
    pos = d.accessor(None, FLOAT, 2 ** 31, "VEC3", min=[0, 0, 0], max=[0, 0, 0],
                     sparse={"count": 1, "indices": {"bufferView": idx, "componentType": USHORT},
                             "values": {"bufferView": val}})
    d.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = pos
    write(BAD, "huge-unbacked.gltf", d.finish())

    d = Doc()
    pos = d.positions([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    idx = d.indices([0, 1, 7])
    d.node(mesh=d.mesh([{"attributes": {"POSITION": pos}, "indices": idx}]))
    write(BAD, "index-out-of-range.gltf", d.finish())

    for name, value in [("nan-position.gltf", float("nan")), ("inf-position.gltf", float("inf"))]:
        d = Doc()
        payload = f32s([0, 0, 0, 1, 0, 0]) + struct.pack("<f", 0.0) + struct.pack("<f", value) \
            + struct.pack("<f", 0.0)
        pos = d.accessor(d.view(payload), FLOAT, 3, "VEC3", min=[0, 0, 0], max=[1, 1, 0])
        d.node(mesh=d.mesh([{"attributes": {"POSITION": pos}}]))
        write(BAD, name, d.finish())

    d = triangle_doc()
    d.doc["nodes"][0]["children"] = [1]
    d.node(root=False, children=[0])
    write(BAD, "node-cycle.gltf", d.finish())

    d = triangle_doc()
    d.doc["nodes"][0]["children"] = [0]
    write(BAD, "node-own-child.gltf", d.finish())

    d = triangle_doc()
    shared = d.node(root=False, mesh=0)
    d.node(children=[shared])
    d.node(children=[shared])
    write(BAD, "node-two-parents.gltf", d.finish())

    d = triangle_doc().finish()
    d["meshes"][0]["primitives"][0]["mode"] = 0
    write(BAD, "no-triangles.gltf", d)

    d = triangle_doc().finish()
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 5
    write(BAD, "position-reference.gltf", d)

    d = triangle_doc().finish()
    d["accessors"][0]["type"] = "VEC2"
    write(BAD, "position-type.gltf", d)

    d = triangle_doc().finish()
    d["accessors"][1]["componentType"] = FLOAT
    write(BAD, "index-type.gltf", d)

    d = triangle_doc()
    d.doc["cameras"] = [{"type": "perspective",
                         "orthographic": {"xmag": 1, "ymag": 1, "zfar": 10, "znear": 0.1}}]
    d.node(camera=0, translation=[0, 0, 3])
    write(BAD, "camera-without-perspective.gltf", d.finish())


if __name__ == "__main__":
    lights()
    strips_and_fans()
    sparse()
    bad_files()
    print("wrote", len(os.listdir(GOOD)), "fixtures and", len(os.listdir(BAD)), "bad files")
