#!/usr/bin/env python3
"""Writes the gltf fuzz target's seed heads into tests/fuzz/corpus/gltf/ (the corpus keeps
what this wrote; run it again only to remake them).

The default head as a .glb is megabytes, past the fuzzer's input limit, so these are small
heads made by hand: a skin of two triangles with a morph target, a 2 x 2 PNG texture, and
the two landmark nodes the loader needs. Beside the one it accepts, variants it must refuse:
no landmarks, an index past the vertices, an accessor past its buffer, a node with two
parents, a cycle, and the file cut short."""
import json
import struct
import sys
import zlib
from pathlib import Path


def png_2x2():
    rows = b"".join(b"\x00" + bytes(px) for px in ([200, 150, 120, 255] * 2, [180, 130, 100, 255] * 2))
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 2, 2, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def glb(document, binary):
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\x00" * (-len(binary) % 4)
    chunks = struct.pack("<I", len(text)) + b"JSON" + text + struct.pack("<I", len(binary)) + b"BIN\x00" + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def head(index_past_end=False, accessor_past_end=False, landmarks=True, shared_child=False, cycle=False):
    positions = struct.pack("<12f", 0, 0, 0.1, 0.02, 0, 0.1, 0.02, 0.02, 0.1, 0, 0.02, 0.1)
    uvs = struct.pack("<8f", 0, 0, 1, 0, 1, 1, 0, 1)
    deltas = struct.pack("<12f", 0, 0, 0.001, 0, 0, 0.001, 0, 0, 0, 0, 0, 0)
    indices = struct.pack("<6H", 0, 1, 2, 0, 2, 9 if index_past_end else 3)
    image = png_2x2()
    parts = [positions, uvs, deltas, indices, image]
    views, binary = [], b""
    for data in parts:
        binary += b"\x00" * (-len(binary) % 4)
        views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(data)})
        binary += data
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": 40 if accessor_past_end else 4, "type": "VEC3"},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
    ]
    nodes = [{"name": "head", "children": [1, 2, 3]}, {"name": "skin", "mesh": 0}]
    if landmarks:
        nodes += [{"name": "landmark.centre", "translation": [0.01, 0.01, 0]},
                  {"name": "landmark.nose_tip", "translation": [0.01, 0.01, 0.12]}]
    else:
        nodes += [{"name": "a"}, {"name": "b"}]
    if shared_child:
        nodes[2]["children"] = [3]  # node 3 is also the head's child
    if cycle:
        nodes[3]["children"] = [0]
    document = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": [{"name": "skin", "extras": {"targetNames": ["lips_spread"]},
                    "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 3, "material": 0,
                                    "targets": [{"POSITION": 2}]}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.8, 0.7, 1], "baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(binary) + (-len(binary) % 4)}],
    }
    return glb(document, binary)


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "corpus" / "gltf"
    out.mkdir(parents=True, exist_ok=True)
    good = head()
    seeds = {
        "head.glb": good,
        "no-landmarks.glb": head(landmarks=False),
        "index-past-the-vertices.glb": head(index_past_end=True),
        "accessor-past-its-buffer.glb": head(accessor_past_end=True),
        "two-parents.glb": head(shared_child=True),
        "cycle.glb": head(cycle=True),
        "cut-short.glb": good[: len(good) // 2],
    }
    for name, data in seeds.items():
        (out / name).write_bytes(data)
        print(f"{out / name}: {len(data)} bytes")


if __name__ == "__main__":
    main()
