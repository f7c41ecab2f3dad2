#!/usr/bin/env python3
"""Writes the stadium scene's debris: 3,000 tiny triangles (about 0.05 units across)
scattered in a ring 25 to 60 units around the origin, 0 to 15 units high. Deterministic
(a fixed linear congruential generator, no numpy), so every run writes the same bytes.

    python3 bench/gen_stadium.py models/generated/stadium-debris.obj
"""
import math
import sys


def lcg(seed):
    state = seed
    while True:
        state = (state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        yield (state >> 11) / float(1 << 53)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "models/generated/stadium-debris.obj"
    rnd = lcg(20261214)
    lines = ["# stadium debris from bench/gen_stadium.py: 3000 tiny triangles"]
    faces = []
    for i in range(3000):
        r = 25 + 35 * next(rnd)
        phi = 2 * math.pi * next(rnd)
        cx, cy, cz = r * math.cos(phi), 15 * next(rnd), r * math.sin(phi)
        for k in range(3):
            a = 2 * math.pi * (k / 3 + 0.1 * next(rnd))
            size = 0.05
            dx, dy, dz = size * math.cos(a), size * math.sin(a), size * (next(rnd) - 0.5)
            lines.append("v %.6f %.6f %.6f" % (cx + dx, cy + dy, cz + dz))
        faces.append("f %d %d %d" % (3 * i + 1, 3 * i + 2, 3 * i + 3))
    with open(out, "w") as f:
        f.write("\n".join(lines + faces) + "\n")


if __name__ == "__main__":
    main()
