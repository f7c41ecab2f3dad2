#!/usr/bin/env bash
# Generates the benchmark models that are too big to commit into models/generated/:
# bigmesh.obj (1,002,252 triangles, 38 MB) and spheres_100k.txt (the peer benchmark's
# deterministic generators, bench/gen_models.py, which need numpy) and the stadium's
# debris (bench/gen_stadium.py). Idempotent; --force regenerates.
set -euo pipefail
cd "$(dirname "$0")/.."
FORCE=0
[ "${1:-}" = "--force" ] && FORCE=1
OUT=models/generated
mkdir -p "$OUT"
PY=python3
if ! "$PY" -c 'import numpy' >/dev/null 2>&1; then
  PY=/usr/bin/python3
  if ! "$PY" -c 'import numpy' >/dev/null 2>&1; then
    echo "bench/setup.sh: installing python3-numpy (Debian)" >&2
    SUDO=(); [ "$(id -u)" -ne 0 ] && SUDO=(sudo)
    "${SUDO[@]}" apt-get update -q && "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q python3-numpy
  fi
fi
if [ "$FORCE" = 1 ] || [ ! -s "$OUT/bigmesh.obj" ]; then
  "$PY" bench/gen_models.py bigmesh --out "$OUT/bigmesh.obj"
fi
if [ "$FORCE" = 1 ] || [ ! -s "$OUT/spheres_100k.txt" ]; then
  "$PY" bench/gen_models.py spheres --count 100000 --seed 1 --out "$OUT/spheres_100k.txt"
fi
if [ "$FORCE" = 1 ] || [ ! -s "$OUT/stadium-debris.obj" ]; then
  python3 bench/gen_stadium.py "$OUT/stadium-debris.obj"
fi
while read -r sum file; do
  got="$(md5sum "$OUT/$file" | cut -d' ' -f1)"
  if [ "$got" = "$sum" ]; then echo "   $file md5 ok"; else echo "   WARNING: $file md5 $got, expected $sum (rerun with --force)"; fi
done <<'SUMS'
37374fa24023f1c4f5cee7f930975dd9 bigmesh.obj
ff55922ca1a13efe3e578fbaa295973f spheres_100k.txt
SUMS
