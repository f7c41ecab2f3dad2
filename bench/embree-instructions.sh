#!/bin/sh
# Instructions by part, ronray against the Embree 3 tracer (README, Performance, "Measured and
# tried in the twelfth round"): one render of a bench scene (default: bunny) at one thread,
# each under valgrind's callgrind. The Embree tracer is a copy of the peer bench's, whose
# device takes its instruction set from E3ISA, built for AVX2 (valgrind 3.19 runs no AVX-512)
# and run with its AVX2 kernels; Embree's library has no symbols, so its kernels show as
# addresses (the two largest are the nearest-hit and any-hit kernels).
#
# Needs valgrind, g++ and Debian's libembree-dev, and the peers' scenes in target/peer-bench
# (`BENCH_OUT=target/peer-bench ../shared/bench/setup.sh`). Run from the repository's root
# after `cargo build --release`; everything it writes goes to target/embree-instructions/.
set -eu
scene=${1:-bunny}
out=target/embree-instructions
mkdir -p "$out"
sed 's|RTCDevice dev = rtcNewDevice(cfg.empty() ? nullptr : cfg.c_str());|if (getenv("E3ISA")) cfg += std::string(cfg.empty() ? "" : ",") + "isa=" + getenv("E3ISA"); RTCDevice dev = rtcNewDevice(cfg.empty() ? nullptr : cfg.c_str());|' \
  ../shared/bench/tools/embree3_trace.cpp > "$out/e3.cpp"
grep -q E3ISA "$out/e3.cpp" || {
  echo "embree-instructions: the tracer's rtcNewDevice line was not found; has embree3_trace.cpp changed?" >&2
  exit 1
}
g++ -O3 -march=haswell -std=c++17 -o "$out/e3" "$out/e3.cpp" -lembree3 -lpthread
(cd target/peer-bench && E3ISA=avx2 valgrind --tool=callgrind \
  --callgrind-out-file="../../$out/embree.out" "../../$out/e3" "scenes/$scene.scn" --threads 1 \
  > "../../$out/embree.log" 2>&1)
valgrind --tool=callgrind --callgrind-out-file="$out/ronray.out" target/release/ronray render \
  "scenes/bench/$scene.ron" -o "$out/ronray.png" --threads 1 --progress never > "$out/ronray.log" 2>&1
for tracer in embree ronray; do
  echo "== $tracer ($scene, one thread): instructions in all, then by function (self)"
  callgrind_annotate --inclusive=no "$out/$tracer.out" 2>/dev/null | grep -E "PROGRAM TOTALS|^ *[0-9,]+ \(" | head -9
done
echo "== ronray's two walks, with the finish of the lanes they keep (inclusive)"
callgrind_annotate --inclusive=yes "$out/ronray.out" 2>/dev/null \
  | grep -E "simd8::intersect_packs_avx2 |mesh_tree::MeshBvh::any_hit " | head -2
