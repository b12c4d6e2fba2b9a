#!/usr/bin/env bash
# Runs every plugin version of an OpenFX bundle folder with its default settings, one `ofx` node
# per version `ofx list` lists (its default context; every required input clip fed the same
# image, optional ones left unconnected), each under a timeout. Prints how many versions loaded,
# then one line per version: id, version, loaded/ran/failed/timeout, and the first line of the
# error; last, the totals.
#
#   scripts/openfx_misc_sweep.sh BUNDLE_FOLDER [IMAGE] [TIMEOUT_SECONDS]
#
# BUNDLE_FOLDER: the folder holding the bundle (e.g. openfx-misc's Misc/Linux-64-release).
# IMAGE: the input (default: a 320×240 RGBA PNG made here, colour ramps under a radial alpha
# from 0 to 1, so plugins see a non-trivial alpha). The `interaxial` binary is $INTERAXIAL,
# else the newer of target/release and target/debug, else the one on PATH.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
bundle=$(cd "${1:?usage: $0 BUNDLE_FOLDER [IMAGE] [TIMEOUT_SECONDS]}" && pwd)
limit=${3:-60}
bin=${INTERAXIAL:-}
if [[ -z $bin ]]; then
    # The newer build: a stale release binary would sweep old code.
    for candidate in "$root/target/release/interaxial" "$root/target/debug/interaxial"; do
        [[ -x $candidate && ( -z $bin || $candidate -nt $bin ) ]] && bin=$candidate
    done
    bin=${bin:-interaxial}
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [[ -n ${2:-} ]]; then
    image=$(realpath "$2")
else
    image=$work/rgba.png
    python3 - "$image" <<'PY'
import struct, sys, zlib
width, height = 320, 240
rows = bytearray()
for y in range(height):
    rows.append(0)
    for x in range(width):
        r2 = ((x - width / 2) / (width / 2)) ** 2 + ((y - height / 2) / (height / 2)) ** 2
        alpha = max(0.0, 1.0 - r2)
        rows += bytes((x * 255 // (width - 1), y * 255 // (height - 1), 128, round(alpha * 255)))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(bytes(rows))) + chunk(b"IEND", b"")
open(sys.argv[1], "wb").write(png)
PY
fi
"$bin" ofx list --path "$bundle" >"$work/list.txt"
sed -n '2p' "$work/list.txt"
sed -n '/^skipped:/,$p' "$work/list.txt"

# One "id<TAB>version<TAB>clip,clip" line per plugin version `ofx list` lists, from its first
# (default) context: its required input clips, or its first input clip when none is required
# (a generator with an optional source).
awk '
    /^plugin = "/ { split($0, q, "\""); id = q[2]; seen = 0; next }
    /^ofx — / { if (id != "" && !seen) { current = id; seen = 1; clips = ""; first = "" } else current = ""; next }
    current != "" && /^  OpenFX plugin / { version = $4; sub(/,$/, "", version) }
    /^  inputs:/ { ins = (current != ""); next }
    /^  outputs:/ { if (ins) print current "\t" version "\t" (clips == "" ? first : clips); ins = 0; next }
    ins && first == "" && $1 !~ /_right$/ { first = $1 }
    ins && / required / && $1 !~ /_right$/ { clips = clips (clips == "" ? "" : ",") $1 }
' "$work/list.txt" | sort -t$'\t' -k1,1 -k2,2V >"$work/plugins.tsv"
echo "loaded $(wc -l <"$work/plugins.tsv") versions of $(cut -f1 "$work/plugins.tsv" | sort -u | wc -l) ids"

ran=0
failed=0
while IFS=$'\t' read -r id version clips; do
    dir="$work/$id-$version"
    mkdir -p "$dir"
    {
        printf 'frames = "1"\n\n[nodes.src]\ntype = "read"\npath = "%s"\n\n' "$image"
        printf '[nodes.fx]\ntype = "ofx"\nplugin = "%s"\nversion = "%s"\npath = "%s"\n' "$id" "$version" "$bundle"
        IFS=, read -ra names <<<"$clips"
        for clip in "${names[@]}"; do printf '%s = "src.image"\n' "$clip"; done
        printf '\n[nodes.out]\ntype = "write"\nimage = "fx.Output"\npath = "out.exr"\n'
    } >"$dir/graph.toml"
    if timeout "$limit" "$bin" run "$dir/graph.toml" >"$dir/log" 2>&1; then
        status=ran
        reason=
        ran=$((ran + 1))
    else
        code=$?
        status=failed
        [[ $code == 124 ]] && status=timeout
        reason=$(grep -m1 -i 'error' "$dir/log" || head -n1 "$dir/log")
        failed=$((failed + 1))
    fi
    printf '%s\t%s\t%s\t%s\n' "$id" "$version" "$status" "$reason"
done <"$work/plugins.tsv"
echo "ran $ran, failed $failed (plugin versions)"
