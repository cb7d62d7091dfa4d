"""Generates the large benchmark inputs: a 1M-triangle OBJ with normals and texture
coordinates (about 100 MB), and a GLB of about 300 MB of buffers and images."""
import json
import math
import struct
import sys

work = sys.argv[1]

# 1. A 708 x 708 grid of quads = 1,000,000 triangles (a rippled sheet).
n = 708
with open(f"{work}/big.obj", "w") as f:
    f.write("o Sheet\n")
    lines = []
    for i in range(n + 1):
        for j in range(n + 1):
            x, z = i / n * 10 - 5, j / n * 10 - 5
            y = 0.2 * math.sin(3 * x) * math.cos(2 * z)
            lines.append(f"v {x:.6f} {y:.6f} {z:.6f}\n")
    f.writelines(lines)
    lines = []
    for i in range(n + 1):
        for j in range(n + 1):
            x, z = i / n * 10 - 5, j / n * 10 - 5
            dx = 0.6 * math.cos(3 * x) * math.cos(2 * z)
            dz = -0.4 * math.sin(3 * x) * math.sin(2 * z)
            l = math.sqrt(dx * dx + 1 + dz * dz)
            lines.append(f"vn {-dx / l:.6f} {1 / l:.6f} {-dz / l:.6f}\n")
    f.writelines(lines)
    lines = [f"vt {i / n:.6f} {j / n:.6f}\n" for i in range(n + 1) for j in range(n + 1)]
    f.writelines(lines)
    lines = []
    for i in range(n):
        for j in range(n):
            a = i * (n + 1) + j + 1
            b, c, d = a + n + 1, a + n + 2, a + 1
            lines.append(f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\nf {a}/{a}/{a} {c}/{c}/{c} {d}/{d}/{d}\n")
    f.writelines(lines)

# 2. A GLB: a box mesh plus 280 MB of image bytes (a PNG signature and filler: bytes pass
# through without being decoded) and 20 MB of extra vertex data.
pos = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
idx = [0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6, 0, 4, 5, 0, 5, 1, 1, 5, 6, 1, 6, 2, 2, 6, 7, 2, 7, 3, 3, 7, 4, 3, 4, 0]
posb = b"".join(struct.pack("<3f", *p) for p in pos)
idxb = b"".join(struct.pack("<H", i) for i in idx) + b"\0\0"
image = b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * (280 * 1024 * 1024 // 256)
extra = bytes(20 * 1024 * 1024)
chunks = [posb, idxb, image, extra]
offsets, blob = [], b""
for c in chunks:
    offsets.append(len(blob))
    blob += c
    blob += b"\0" * (-len(blob) % 4)
views = [{"buffer": 0, "byteOffset": offsets[k], "byteLength": len(c)} for k, c in enumerate(chunks)]
views[1]["byteLength"] = len(idx) * 2
doc = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "Box", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]},
        {"bufferView": 1, "componentType": 5123, "count": len(idx), "type": "SCALAR"},
    ],
    "bufferViews": views,
    "images": [{"bufferView": 2, "mimeType": "image/png"}],
    "buffers": [{"byteLength": len(blob)}],
}
js = json.dumps(doc).encode()
js += b" " * (-len(js) % 4)
with open(f"{work}/big.glb", "wb") as f:
    f.write(b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + 8 + len(blob)))
    f.write(struct.pack("<I", len(js)) + b"JSON" + js)
    f.write(struct.pack("<I", len(blob)) + b"BIN\0" + blob)
