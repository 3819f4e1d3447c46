#!/usr/bin/env python3
"""Writes the seed corpora of the glTF fuzz targets into fuzz/seeds/<target>/ (not committed).

Python 3 standard library only, run from anywhere: `python3 fuzz/make_seeds.py [MAX_LEN]`.

gltf_json  every .gltf of tests/data/ and of ../shared/gltf-samples/ (when present) with its
           external buffers embedded as base64 `data:` URIs, and the JSON chunk of every .glb
           with the BIN chunk embedded the same way; written as compact JSON.
glb        every .glb, and every .gltf above repacked as a GLB (buffers[0] moved into the BIN
           chunk).

Both also get the malformed files of tests/data/bad/ of their kind. Inputs longer than MAX_LEN
bytes (default 131072) are left out: libFuzzer would cut them to -max_len, which turns them
into truncated files that teach it nothing. Duck (SCEA licence) and BoxTextured (Cesium
trademark logo) are skipped so that everything derived from the seeds stays CC0 / CC-BY 4.0.
The EXR seeds are written by pathlab itself and by fuzz/tools/exr-seeds (see README.md).
"""

import base64
import hashlib
import json
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SOURCES = [os.path.join(REPO, "tests", "data"), os.path.join(REPO, "..", "shared", "gltf-samples")]
SKIP = ("Duck", "BoxTextured")
MAX_LEN = int(sys.argv[1]) if len(sys.argv) > 1 else 131072


def data_uri(payload):
    return "data:application/octet-stream;base64," + base64.b64encode(payload).decode("ascii")


def split_glb(blob):
    """(json dict, bin bytes or None) of a well-formed GLB, else None."""
    if len(blob) < 20 or blob[:4] != b"glTF":
        return None
    offset, doc, binary = 12, None, None
    while offset + 8 <= len(blob):
        length, kind = struct.unpack_from("<I4s", blob, offset)
        body = blob[offset + 8 : offset + 8 + length]
        if kind == b"JSON" and doc is None:
            try:
                doc = json.loads(body)
            except ValueError:
                return None
        elif kind == b"BIN\0" and binary is None:
            binary = bytes(body)
        offset += 8 + ((length + 3) & ~3)
    return (doc, binary) if doc is not None else None


def make_glb(doc, binary):
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    if binary is not None:
        binary += b"\0" * (-len(binary) % 4)
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def embed(doc, folder):
    """The document with every external buffer replaced by a data: URI (None if one is missing)."""
    doc = json.loads(json.dumps(doc))
    for buffer in doc.get("buffers", []):
        uri = buffer.get("uri")
        if uri is None or uri.startswith("data:"):
            continue
        path = os.path.join(folder, uri)
        if not os.path.isfile(path):
            return None
        with open(path, "rb") as f:
            buffer["uri"] = data_uri(f.read())
    return doc


def to_glb(doc):
    """Moves buffers[0] (a data: URI) into a BIN chunk."""
    doc = json.loads(json.dumps(doc))
    buffers = doc.get("buffers", [])
    binary = None
    if buffers and buffers[0].get("uri", "").startswith("data:"):
        binary = base64.b64decode(buffers[0].pop("uri").split(",", 1)[1])
    return make_glb(doc, binary)


def main():
    out = {name: {} for name in ("gltf_json", "glb")}

    def add(target, label, payload):
        if len(payload) <= MAX_LEN:
            out[target][label] = payload

    for source in SOURCES:
        if not os.path.isdir(source):
            continue
        for folder, _, files in sorted(os.walk(source)):
            if any(s in folder for s in SKIP):
                continue
            bad = os.path.basename(folder) == "bad"
            for name in sorted(files):
                path = os.path.join(folder, name)
                with open(path, "rb") as f:
                    blob = f.read()
                label = os.path.relpath(path, source).replace(os.sep, "_")
                if bad:
                    add("glb" if blob.startswith(b"glTF") else "gltf_json", label, blob)
                    continue
                if name.endswith(".gltf"):
                    doc = embed(json.loads(blob), folder)
                    if doc is None:
                        continue
                    add("gltf_json", label, json.dumps(doc, separators=(",", ":")).encode())
                    add("glb", label + ".glb", to_glb(doc))
                elif name.endswith(".glb"):
                    add("glb", label, blob)
                    parts = split_glb(blob)
                    if parts is not None:
                        doc, binary = parts
                        if binary is not None and doc.get("buffers"):
                            doc["buffers"][0]["uri"] = data_uri(binary)
                        add("gltf_json", label + ".gltf",
                            json.dumps(doc, separators=(",", ":")).encode())

    for target, files in out.items():
        folder = os.path.join(HERE, "seeds", target)
        os.makedirs(folder, exist_ok=True)
        seen = set()
        for label, payload in sorted(files.items()):
            digest = hashlib.sha1(payload).hexdigest()
            if digest in seen:
                continue
            seen.add(digest)
            with open(os.path.join(folder, label), "wb") as f:
                f.write(payload)
        print(f"{target}: {len(seen)} seeds in {os.path.relpath(folder, REPO)}")


if __name__ == "__main__":
    main()
