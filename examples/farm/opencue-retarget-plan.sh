#!/bin/sh
# The command of a one-frame OpenCue layer that plans a retarget over a whole shot: it reads
# (or matches) the disparities of every frame, computes one plan (baseline scale and vergence
# shift, constant over the shot so the depth does not breathe), prints it, and saves the
# pipeline that applies it. A second, chunked layer that depends on this one renders that
# pipeline with opencue-layer.sh:
#
#   layer "plan"   (frame range 1, chunk 1):
#     opencue-retarget-plan.sh /shots/shot010 1001-1100 12 15 1.44 3
#   layer "render" (frame range 1001-1100, chunk 10, depends on "plan", layer on layer):
#     opencue-layer.sh /shots/shot010/retarget.toml #FRAME_START# #FRAME_END#
#
# Arguments: the shot folder (left.####.exr and right.####.exr in it; the new views go to
# tv/left.####.exr and tv/right.####.exr, the pipeline to retarget.toml), the shot's frames,
# then the source screen's width and viewing distance and the target's (metres).
#
# Exit codes: 0 the pipeline is saved, 2 a bad option or a budget that cannot be met (the
# message says what is possible; a retry fails the same way), 1 anything else (retry).
set -eu
if [ "$#" -ne 6 ]; then
    echo "usage: $0 SHOT_FOLDER FRAMES SOURCE_WIDTH SOURCE_DISTANCE TARGET_WIDTH TARGET_DISTANCE" >&2
    exit 2
fi
shot=$1
exec interaxial retarget --left "$shot/left.####.exr" --right "$shot/right.####.exr" --match \
    --frames "$2" \
    --source-width "$3" --source-distance "$4" --target-width "$5" --target-distance "$6" \
    --out-left "$shot/tv/left.####.exr" --out-right "$shot/tv/right.####.exr" \
    --save-pipeline "$shot/retarget.toml"
