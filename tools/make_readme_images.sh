#!/usr/bin/env bash
# Regenerate the README's pictures of the bundled sample in one command:
#   docs/images/posture.png  the still beside the recording (filmed vs optimal at the edge)
#   docs/images/replay.png   the real Rerun viewer, headless, late in the take-off
# Usage: tools/make_readme_images.sh [SESSION]   (default: sample_data/li-baoquan-k45)
# Needs a Vulkan driver for the screenshot (Debian: mesa-vulkan-drivers libvulkan1).
set -euo pipefail
cd "$(dirname "$0")/.."
session="${1:-sample_data/li-baoquan-k45}"
skijump=.venv/bin/skijump
python=.venv/bin/python
out="$(mktemp -d)"  # fresh: an unchanged session in an old folder would be skipped
trap 'rm -rf "$out"' EXIT

"$skijump" run "$session" --out "$out"
results="$(find "$out" -mindepth 1 -maxdepth 1 -type d ! -name '.*' | head -n 1)"
# "Late in the take-off": 90 % of the way from take-off start to the edge (the last stage).
at_s="$("$python" -c 'import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(round(0.9 * float(rows[-1]["time_s"]), 4))' "$results/stages.csv")"

mkdir -p docs/images
cp "$results/posture.png" docs/images/posture.png
"$skijump" replay "$results/recording.rrd" --screenshot docs/images/replay.png --at "$at_s"
echo "docs/images/posture.png, docs/images/replay.png (replay at takeoff_time $at_s s)"
