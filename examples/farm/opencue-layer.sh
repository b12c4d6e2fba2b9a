#!/bin/sh
# The command of an OpenCue layer that runs an Interaxial pipeline file, one frame chunk per
# OpenCue frame. Give the layer the shot's frame range and a chunk size (CueSubmit's "Frame
# Spec" and "Chunk Size", or a PyOutline layer's range and chunk) and this command:
#
#   opencue-layer.sh /shots/shot010/interaxial.toml #FRAME_START# #FRAME_END#
#
# OpenCue replaces #FRAME_START# and #FRAME_END# with the first and last frame of each chunk,
# and RQD sets CUE_THREADS to the cores it booked, which `--threads 0` picks up (unless
# RAYON_NUM_THREADS is set). The pipeline file's own `frames` bounds the chunk.
#
# Exit codes: 0 every frame of the chunk is done, 1 a frame failed (retry the OpenCue frame:
# the retry skips the frames whose outputs exist and clears what a killed attempt left staged),
# 2 a bad pipeline file or option (fix it; a retry fails the same way). The per-chunk JSON
# report goes beside the pipeline file, in interaxial-reports/.
set -eu
if [ "$#" -ne 3 ]; then
    echo "usage: $0 GRAPH.toml FIRST_FRAME LAST_FRAME" >&2
    exit 2
fi
graph=$1
start=$2
end=$3
exec interaxial run "$graph" --chunk "$start-$end" --threads 0 --skip-existing --keep-going \
    --report "$(dirname "$graph")/interaxial-reports/interaxial-$start-$end.json"
