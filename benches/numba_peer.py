#!/usr/bin/env python3
"""The `synth` path's four stages side by side with the numba peer, in one run.

    cargo build --release --bin interaxial
    python3 benches/numba_peer.py PEER_DIR [--rounds 3] [--runs 3] [--bin target/release/interaxial]...

PEER_DIR is the numba implementation of the paper's stages (its README: `pip install numpy
scipy pillow numba`). Its `synth_scene.py --hd` makes the HD synthetic scene (1920x1080, left
and right PNG, exact disparities as PFM and NPY); its `nvs_ref.run_pipeline` (numba engine)
times its stages, and `view total` is backward maps + synthesis + confidence + diffusion, as
its `bench_ref.py` reports it (without the matcher, which that script also runs). Round by
round this alternates one run of the peer (median of --runs timed runs after a warm-up, in a
process of its own, the compiled kernels cached in the temporary folder) with --runs runs of

    interaxial synth --left left.png --right right.png --disp-left disp_left.pfm \
        --disp-right disp_right.pfm --alpha 0.5 --out o.png --json t.json

on the same files, each timed as the sum of the four stage timings of its report
(`backward_maps`, `synthesize`, `confidence`, `diffuse`; median of the runs), for each `--bin`
given (several compare builds; default: the release build). It prints every round, the medians
over the rounds and the ratio peer / Interaxial (target: at least 10).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

STAGES = ("backward_maps", "synthesize", "confidence", "diffuse")


# Times the peer's four stages in its own process: its `run_pipeline` on the scene, numba
# engine, one warm-up run (compilation, page faults) and then `runs` timed runs; prints the
# median `view total` in ms.
PEER_TIMER = """
import os, statistics, sys
sys.path.insert(0, sys.argv[1])
import nvs_ref
scene, runs = sys.argv[2], int(sys.argv[3])
views = [nvs_ref.read_image(os.path.join(scene, name)) for name in ("left.png", "right.png")]
maps = [nvs_ref.read_disparity(os.path.join(scene, name)) for name in ("disp_left.npy", "disp_right.npy")]
nvs_ref.run_pipeline(*views, *maps, 0.5, engine="numba")
totals = []
for _ in range(runs):
    timings = {}
    nvs_ref.run_pipeline(*views, *maps, 0.5, engine="numba", timings=timings)
    totals.append(sum(timings[stage] for stage in ("backward", "synthesis", "confidence", "diffusion")))
print(statistics.median(totals) * 1e3)
"""


def peer_view_total(peer: str, scene: str, runs: int, workdir: str) -> float:
    """The peer's `view total` in ms (median of its runs after a warm-up)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(workdir, "numba_cache"))
    out = subprocess.run([sys.executable, "-c", PEER_TIMER, peer, scene, str(runs)], check=True, env=env,
                         stdout=subprocess.PIPE, text=True).stdout
    return float(out.split()[-1])


def synth_stages(binary: str, scene: str, runs: int, workdir: str) -> tuple[float, dict[str, float]]:
    """The sum of `synth`'s four stage timings in ms (median of `runs`), and each stage's median."""
    report = os.path.join(workdir, "t.json")
    per_stage: dict[str, list[float]] = {stage: [] for stage in STAGES}
    totals = []
    for _ in range(runs):
        subprocess.run(
            [binary, "synth", "--left", os.path.join(scene, "left.png"), "--right",
             os.path.join(scene, "right.png"), "--disp-left", os.path.join(scene, "disp_left.pfm"),
             "--disp-right", os.path.join(scene, "disp_right.pfm"), "--alpha", "0.5", "--out",
             os.path.join(workdir, "o.png"), "--json", report],
            check=True)
        with open(report) as f:
            timings = json.load(f)["timings_ms"]
        for stage in STAGES:
            per_stage[stage].append(timings[stage])
        totals.append(sum(timings[stage] for stage in STAGES))
    return statistics.median(totals), {stage: statistics.median(v) for stage, v in per_stage.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("peer", help="the numba peer's folder")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--bin", action="append", help="an interaxial binary (repeatable)")
    args = parser.parse_args()
    binaries = args.bin or [os.path.join(os.path.dirname(__file__), "..", "target", "release", "interaxial")]
    with tempfile.TemporaryDirectory() as workdir:
        scene = os.path.join(workdir, "scene")
        subprocess.run([sys.executable, os.path.join(args.peer, "synth_scene.py"), "--hd", "--out", scene],
                       check=True, stdout=subprocess.DEVNULL)
        peers, ours = [], {binary: [] for binary in binaries}
        for index in range(args.rounds):
            peer = peer_view_total(args.peer, scene, args.runs, workdir)
            peers.append(peer)
            print(f"round {index + 1}: numba view total {peer:.1f} ms", flush=True)
            for binary in binaries:
                total, stages = synth_stages(binary, scene, args.runs, workdir)
                ours[binary].append(total)
                detail = ", ".join(f"{stage} {ms:.1f}" for stage, ms in stages.items())
                print(f"  {binary}: synth's four stages {total:.1f} ms ({detail}), ratio {peer / total:.2f}",
                      flush=True)
        peer = statistics.median(peers)
        print(f"\nmedian of {args.rounds} rounds: numba {peer:.1f} ms; load average {os.getloadavg()}")
        for binary, totals in ours.items():
            total = statistics.median(totals)
            print(f"  {binary}: {total:.1f} ms, ratio **{peer / total:.2f}** (target: at least 10)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
