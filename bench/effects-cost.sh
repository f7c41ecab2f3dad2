#!/bin/sh
# What mirrors and glass cost (README, "Mirrors, glass and the effect plan"): renders the
# reference scene and variants of it with the blue sphere a mirror, the red sphere glass,
# or both, at 1280 x 960 (2 x 2 samples) on one thread, and prints the rays by kind and the CPU time of each. Run from the
# repository's root after `cargo build --release`; the scenes go to target/.
set -eu
mirror='"blue": Mirror(inner: Phong(inner: SingleColor((0, 0, 1)), ambient: (0.05, 0.05, 0.05), diffuse: 0.4, specular: 1.0, shininess: 15), reflectance: (0.6, 0.6, 0.6)), "unused-blue": Phong('
glass='"red": Dielectric(ior: 1.5, tint: (1, 0.8, 0.8)), "unused-red": Phong('
for variant in reference mirror glass both; do
  case $variant in
    reference) sed 's#"\.\./models/#"../models/#' scenes/demo.ron ;;
    mirror) sed "s#\"blue\": Phong(#$mirror#" scenes/demo.ron ;;
    glass) sed "s#\"red\": Phong(#$glass#" scenes/demo.ron ;;
    both) sed "s#\"blue\": Phong(#$mirror#; s#\"red\": Phong(#$glass#" scenes/demo.ron ;;
  esac | sed 's/width: 640, height: 480/width: 1280, height: 960/' > "target/effects-$variant.ron"
  /usr/bin/time -f "$variant: %U s CPU" ./target/release/ronray render \
    "target/effects-$variant.ron" -o "target/effects-$variant.png" --threads 1 --stats 2>&1 \
    | grep -E "^rays|CPU"
done
