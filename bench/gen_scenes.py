#!/usr/bin/env python3
"""Writes the benchmark scenes as ronray scenes (scenes/bench/*.ron) from the peer
benchmark's machine-readable scene descriptions (bench/json/*.json, copied from the
peer benchmark so the repo stands alone), plus the "stadium" scene.

    python3 bench/gen_scenes.py            # rewrites scenes/bench/*.ron

The peers' conventions are kept exactly: a right-handed world, one sample through the
pixel centre, sRGB output, two-sided Phong with ambient = ambient * colour, no fall-off.
ronray's camera takes a film at a distance instead of a field of view, so the film is
2 tan(vfov/2) * aspect wide and 2 tan(vfov/2) high at distance 1. Ground planes are
infinite (POV-Ray's choice; the Embree tracer uses 400 x 400 squares, see
../shared/bench/scenes.md, "Planes").
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(ROOT, "scenes", "bench")


def v(x):
    return "(%s)" % ", ".join(fmt(c) for c in x)


def fmt(c):
    return "%.9g" % float(c)


def phong(color, kd, ks, n, ambient):
    amb = [ambient * c for c in color]
    return ("Phong(inner: SingleColor(%s), ambient: %s, diffuse: %s, specular: %s, shininess: %s, two_sided: true)"
            % (v(color), v(amb), fmt(kd), fmt(ks), fmt(n)))


def shader(m, ambient):
    base = phong(m["color"], m["kd"], m["ks"], m["shininess"], ambient)
    if "checker" not in m:
        return base
    odd = phong(m["checker"]["color2"], m["kd"], m["ks"], m["shininess"], ambient)
    # ronray's plane UV for the normal (0, 1, 0) is (-z, -x): floor(-z) + floor(-x) has the
    # parity of floor(x) + floor(z) away from the tile edges, so `even` is the first colour.
    return "Checkerboard(\n            even: %s,\n            odd: %s,\n            scale: %s,\n        )" % (
        base, odd, fmt(m["checker"]["size"]))


def camera(c, w, h):
    th = math.tan(math.radians(c["vfov"]) / 2)
    tw = th * w / h
    return ("    camera: (\n        position: %s,\n        look_at: %s,\n        up: %s,\n"
            "        distance: 1,\n        width: %.9f,\n        height: %.9f,\n        handedness: Right,\n    ),\n"
            % (v(c["eye"]), v(c["look_at"]), v(c["up"]), 2 * tw, 2 * th))


def model_path(f):
    name = os.path.basename(f)
    if name == "bunny.obj":
        return "../../models/bench-bunny.obj"
    return "../../models/generated/" + name


def scene(d, extra_objects=(), note=""):
    out = ["// Peer benchmark scene `%s` (../shared/bench/scenes.md), written by bench/gen_scenes.py.\n" % d["name"]]
    if note:
        out.append(note)
    out.append("Scene(\n")
    out.append(camera(d["camera"], d["width"], d["height"]))
    out.append("    image: (width: %d, height: %d, samples: 1, pattern: Centered, transfer: Srgb),\n" % (d["width"], d["height"]))
    out.append("    background: %s,\n" % v(d["background"]))
    out.append("    lights: [\n")
    for l in d["lights"]:
        out.append("        Point(position: %s, color: %s),\n" % (v(l["pos"]), v(l["color"])))
    out.append("    ],\n    shaders: {\n")
    for name, m in d["materials"].items():
        out.append('        "%s": %s,\n' % (name, shader(m, d["ambient"])))
    out.append("    },\n    objects: [\n")
    for o in d["objects"]:
        t = o["type"]
        if t == "plane":
            out.append('        Plane(normal: %s, point: %s, shader: "%s"),\n' % (v(o["normal"]), v(o["point"]), o["material"]))
        elif t == "sphere":
            out.append('        Sphere(center: %s, radius: %s, shader: "%s"),\n' % (v(o["center"]), fmt(o["radius"]), o["material"]))
        elif t == "triangle":
            a, b, c = o["v"]
            out.append('        Triangle(a: %s, b: %s, c: %s, shader: "%s"),\n' % (v(a), v(b), v(c), o["material"]))
        elif t == "mesh":
            out.append('        Mesh(file: "%s", offset: (0, 0, 0), shader: "%s"),\n' % (model_path(o["file"]), o["material"]))
        elif t == "spheres":
            out.append('        Spheres(file: "%s", shaders: [%s]),\n' % (model_path(o["file"]), ", ".join('"%s"' % m for m in o["materials"])))
        else:
            raise SystemExit("unknown object type " + t)
    out.extend(extra_objects)
    out.append("    ],\n)\n")
    return "".join(out)


def main():
    os.makedirs(OUT, exist_ok=True)
    for name in ["spheres-planes", "bunny", "big-mesh", "many-spheres"]:
        with open(os.path.join(HERE, "json", name + ".json")) as f:
            d = json.load(f)
        with open(os.path.join(OUT, name + ".ron"), "w") as f:
            f.write(scene(d))
    # The stadium: the bunny scene's bunny, a floor of two huge triangles instead of the
    # plane, and 3,000 tiny triangles scattered in a wide ring around it (bench/gen_stadium.py).
    with open(os.path.join(HERE, "json", "bunny.json")) as f:
        d = json.load(f)
    d["name"] = "stadium"
    d["camera"] = {"eye": [0, 18, 75], "look_at": [0, 4, 0], "up": [0, 1, 0], "vfov": 40.0}
    d["lights"] = [{"pos": [20, 60, 40], "color": [1, 1, 1]}]
    d["objects"] = [o for o in d["objects"] if o["type"] != "plane"]
    d["materials"]["debris"] = {"color": [0.9, 0.35, 0.2], "kd": 0.7, "ks": 0.3, "shininess": 20}
    # A triangle's UV is its barycentrics, so a checkerboard on a huge triangle is one tile:
    # the floor gets a plain colour instead.
    d["materials"]["floor"] = {"color": [0.8, 0.8, 0.8], "kd": 0.8, "ks": 0.0, "shininess": 1}
    del d["materials"]["ground"]
    s = 1.0e4
    y = -0.0032
    floor = [
        '        Triangle(a: (%s, %s, %s), b: (%s, %s, %s), c: (%s, %s, %s), shader: "floor"),\n' % (
            fmt(-s), fmt(y), fmt(-s), fmt(s), fmt(y), fmt(-s), fmt(s), fmt(y), fmt(s)),
        '        Triangle(a: (%s, %s, %s), b: (%s, %s, %s), c: (%s, %s, %s), shader: "floor"),\n' % (
            fmt(-s), fmt(y), fmt(-s), fmt(s), fmt(y), fmt(s), fmt(-s), fmt(y), fmt(s)),
        '        Mesh(file: "../../models/generated/stadium-debris.obj", offset: (0, 0, 0), shader: "debris"),\n',
    ]
    note = ("// The stadium (issue 6): the bench bunny on a floor of two huge triangles (20,000 units\n"
            "// wide), among 3,000 tiny triangles scattered in a ring around it. Huge and tiny\n"
            "// primitives together defeat builders that split space without weighing cost.\n")
    with open(os.path.join(OUT, "stadium.ron"), "w") as f:
        f.write(scene(d, floor, note))


if __name__ == "__main__":
    main()
