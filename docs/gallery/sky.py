"""Writes docs/gallery/sky.hdr: a 128 × 64 equirectangular sky (Radiance RGBE, flat scanlines)
for the gallery's lit renders: a blue-to-white gradient above the horizon, a grey ground and a
small warm sun 35 degrees up, so that normal maps and glossy reflections show (a uniform sky, the
default for a scene without lights, shows neither). Python 3 standard library only.

pathlab's convention (src/light/environment.rs): Y up; u = atan2(z, x) / 2pi, v = theta / pi
from +Y; texel (0, 0) is the top left.
"""
import math
import os

W, H = 128, 64
SUN_ELEVATION = math.radians(35.0)
SUN_AZIMUTH = math.radians(60.0)
SUN_RADIUS = math.radians(4.0)
SUN = (40.0, 36.0, 30.0)


def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes([0, 0, 0, 0])
    e = math.frexp(m)[1]
    s = 256.0 / (2.0 ** e)
    return bytes([int(r * s), int(g * s), int(b * s), e + 128])


def radiance(theta, phi):
    d = (math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi))
    sun = (math.cos(SUN_ELEVATION) * math.cos(SUN_AZIMUTH), math.sin(SUN_ELEVATION),
           math.cos(SUN_ELEVATION) * math.sin(SUN_AZIMUTH))
    if math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(d, sun))))) < SUN_RADIUS:
        return SUN
    up = d[1]
    if up < 0.0:
        return (0.25, 0.23, 0.2)
    t = up ** 0.5
    return (0.9 - 0.5 * t, 0.95 - 0.35 * t, 1.0)


def main():
    rows = []
    for y in range(H):
        theta = (y + 0.5) / H * math.pi
        row = b"".join(rgbe(*radiance(theta, (x + 0.5) / W * 2.0 * math.pi)) for x in range(W))
        rows.append(row)
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sky.hdr")
    with open(out, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
        f.write(f"-Y {H} +X {W}\n".encode("ascii"))
        f.write(b"".join(rows))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
