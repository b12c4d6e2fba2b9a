#!/usr/bin/env bash
# Runs every plugin of an OpenFX bundle folder with its default settings, one `ofx` node per
# plugin (its default context; every required input clip fed the same image, optional ones left
# unconnected), each under a timeout, and prints one line per plugin: id, ran/failed/timeout,
# and the first line of the error.
#
#   scripts/openfx_misc_sweep.sh BUNDLE_FOLDER [IMAGE] [TIMEOUT_SECONDS]
#
# BUNDLE_FOLDER: the folder holding the bundle (e.g. openfx-misc's Misc/Linux-64-release).
# IMAGE: the input (default: the Art scene's view1.png of ../shared/data/middlebury, beside the
# checkout). The `interaxial` binary is $INTERAXIAL, else target/release, else target/debug, else
# the one on PATH.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
bundle=$(cd "${1:?usage: $0 BUNDLE_FOLDER [IMAGE] [TIMEOUT_SECONDS]}" && pwd)
image=$(realpath "${2:-$root/../shared/data/middlebury/Art/view1.png}")
limit=${3:-60}
bin=${INTERAXIAL:-}
if [[ -z $bin ]]; then
    for candidate in "$root/target/release/interaxial" "$root/target/debug/interaxial"; do
        [[ -x $candidate ]] && bin=$candidate && break
    done
    bin=${bin:-interaxial}
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" ofx list --path "$bundle" >"$work/list.txt"
sed -n '2p' "$work/list.txt"
sed -n '/^skipped:/,$p' "$work/list.txt"

# One "id<TAB>clip,clip" line per plugin, from its first (default) context: its required input
# clips, or its first input clip when none is required (a generator with an optional source).
# Of several versions of one id, the highest (the one the host picks).
awk '
    /^plugin = "/ { split($0, q, "\""); id = q[2]; seen = 0; next }
    /^ofx — / { if (id != "" && !seen) { current = id; seen = 1; clips = ""; first = "" } else current = ""; next }
    current != "" && /^  OpenFX plugin / { version = $4; sub(/,$/, "", version) }
    /^  inputs:/ { ins = (current != ""); next }
    /^  outputs:/ { if (ins) print current "\t" version "\t" (clips == "" ? first : clips); ins = 0; next }
    ins && first == "" && $1 !~ /_right$/ { first = $1 }
    ins && / required / && $1 !~ /_right$/ { clips = clips (clips == "" ? "" : ",") $1 }
' "$work/list.txt" | sort -t$'\t' -k1,1 -k2,2V |
    awk -F'\t' '{ last[$1] = $3; if (!($1 in seen)) { seen[$1] = 1; order[n++] = $1 } }
        END { for (i = 0; i < n; i++) print order[i] "\t" last[order[i]] }' >"$work/plugins.tsv"

ran=0
failed=0
while IFS=$'\t' read -r id clips; do
    dir="$work/$id"
    mkdir -p "$dir"
    {
        printf 'frames = "1"\n\n[nodes.src]\ntype = "read"\npath = "%s"\n\n' "$image"
        printf '[nodes.fx]\ntype = "ofx"\nplugin = "%s"\npath = "%s"\n' "$id" "$bundle"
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
    printf '%s\t%s\t%s\n' "$id" "$status" "$reason"
done <"$work/plugins.tsv"
echo "ran $ran, failed $failed"
