#!/bin/sh
# What soft shadows cost (README, "Lights and soft shadows"): renders
# scenes/effects/soft-shadows.ron with its sphere light at 1 x 1 to 16 x 16 samples, on one
# thread, and prints the shadow rays and the CPU time of each. Run from the repository's
# root after `cargo build --release`; the scenes go to target/.
set -eu
for n in 1 2 4 6 8 16; do
  sed "s/samples: 6)/samples: $n)/; s#\"../../models/#\"../models/#" \
    scenes/effects/soft-shadows.ron > "target/soft-$n.ron"
  /usr/bin/time -f "light samples $n x $n: %U s CPU" ./target/release/ronray render \
    "target/soft-$n.ron" -o "target/soft-$n.png" --threads 1 --stats 2>&1 | grep -E "^rays|CPU"
done
