#!/usr/bin/env python3
"""Writes tests/data/fuzz/huge/: tiny files that declare huge sizes (tests/fuzz_corpus.rs).

Python 3 standard library only: `python3 tests/data/fuzz/make_huge.py`. The outputs are
committed; rerunning the script reproduces them byte for byte. Each file is a few hundred bytes
but declares a count or length of gigabytes (or one whose product overflows 64 bits); the loader
must refuse it with an error naming the element, before allocating anything of that size.
The expected substrings of each error are listed in tests/fuzz_corpus.rs.
"""

import base64
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "huge")
FLOAT, USHORT = 5126, 5123

# One triangle: 3 float VEC3 positions (36 bytes) and 3 u16 indices (6 bytes).
DATA = b"".join(struct.pack("<3f", *p) for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0)])
DATA += struct.pack("<3H", 0, 1, 2)


def doc(**patch):
    """A one-triangle glTF, with `patch` applied to its accessors / views / buffers."""
    d = {
        "asset": {"version": "2.0", "generator": "pathlab tests/data/fuzz/make_huge.py"},
        "buffers": [{"byteLength": len(DATA),
                     "uri": "data:application/octet-stream;base64,"
                            + base64.b64encode(DATA).decode("ascii")}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "accessors": [{"bufferView": 0, "componentType": FLOAT, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": USHORT, "count": 3, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    }
    for key, (index, fields) in patch.items():
        d[key][index].update(fields)
    return d


def write(name, payload):
    os.makedirs(OUT, exist_ok=True)
    if isinstance(payload, dict):
        payload = (json.dumps(payload, indent=1) + "\n").encode()
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(payload)


def glb(json_len=None, bin_len=None, total=None):
    """Box-free GLB of the triangle above, with chunk or total lengths overridden."""
    d = doc()
    del d["buffers"][0]["uri"]
    text = json.dumps(d, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary = DATA + b"\0" * (-len(DATA) % 4)
    chunks = struct.pack("<I4s", len(text) if json_len is None else json_len, b"JSON") + text
    chunks += struct.pack("<I4s", len(binary) if bin_len is None else bin_len, b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks) if total is None else total) + chunks


def main():
    # Accessor counts: 2^31 elements of 12 bytes (24 GiB), and counts whose byte size overflows
    # u64: u64::MAX elements, and 2^62 + 1 elements with a 252-byte stride.
    write("accessor-count-2p31.gltf", doc(accessors=(0, {"count": 2**31})))
    write("accessor-count-u64-max.gltf", doc(accessors=(0, {"count": 2**64 - 1})))
    d = doc(accessors=(0, {"count": 2**62 + 1}), bufferViews=(0, {"byteStride": 252}))
    write("accessor-stride-overflow.gltf", d)
    write("indices-count-2p31.gltf", doc(accessors=(1, {"count": 2**31})))
    # Without a buffer view the elements are zeros: nothing in the file bounds the count.
    d = doc(accessors=(0, {"count": 2**32}))
    del d["accessors"][0]["bufferView"]
    write("unbacked-count-2p32.gltf", d)
    # A sparse count above the (small) accessor count, and one of 2^31 on a 2^31 accessor.
    sparse = {"count": 2**31, "indices": {"bufferView": 1, "componentType": USHORT},
              "values": {"bufferView": 0}}
    write("sparse-count-2p31.gltf", doc(accessors=(0, {"sparse": sparse})))
    d = doc(accessors=(0, {"count": 2**31, "sparse": sparse}))
    del d["accessors"][0]["bufferView"]
    write("sparse-unbacked-2p31.gltf", d)
    # Zero-filled (sparse, unbacked) positions at the per-accessor limit, 2^20, drawn by five
    # nodes: 5 x 2^20 zero elements (1.7 M triangles) from 900 bytes, over the scene-wide limit.
    # (Before that limit, 2^24 of them on five nodes took 6 GB and 50 s to load.)
    few = {"count": 3, "indices": {"bufferView": 1, "componentType": USHORT},
           "values": {"bufferView": 0}}
    d = doc(accessors=(0, {"count": 2**20, "sparse": few}), nodes=(0, {"name": "a"}))
    del d["accessors"][0]["bufferView"]
    del d["meshes"][0]["primitives"][0]["indices"]
    d["nodes"] = [{"mesh": 0} for _ in range(5)]
    d["scenes"][0]["nodes"] = list(range(5))
    write("unbacked-instanced-5x2p20.gltf", d)
    d = doc(accessors=(0, {"count": 2**24, "sparse": few}))
    del d["accessors"][0]["bufferView"]
    del d["meshes"][0]["primitives"][0]["indices"]
    write("unbacked-count-2p24.gltf", d)
    # Buffer and view lengths: a 2^62-byte buffer holding 42 bytes, and a view whose
    # offset + length overflows u64.
    write("buffer-length-2p62.gltf", doc(buffers=(0, {"byteLength": 2**62})))
    d = doc(bufferViews=(0, {"byteOffset": 2**64 - 8, "byteLength": 36}))
    write("view-offset-overflow.gltf", d)

    # GLB containers of about 600 bytes that declare 4 GiB.
    write("glb-total-length-4gib.glb", glb(total=0xFFFFFFFF))
    write("glb-json-chunk-4gib.glb", glb(json_len=0xFFFFFFFF))
    write("glb-bin-chunk-4gib.glb", glb(bin_len=0xFFFFFFFF))


if __name__ == "__main__":
    main()
