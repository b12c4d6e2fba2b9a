#!/usr/bin/env python3
"""Interaxial's optical flow against OpenCV's DIS, side by side on the same frames:

    python3 -m pip install opencv-python-headless numpy
    python3 benches/flow_vs_dis.py [--frames K] [--rounds R]

It runs `cargo bench --bench flow -- --write DIR` (the moving synthetic scene's left view,
frames 0..K as 8-bit grey, at 1920x1080 and 480x270, and each of our presets timed on them,
see benches/flow.rs), then OpenCV's `DISOpticalFlow` (presets fast and medium) on the same
frames, each frame's motion computed from the frame before, R rounds. It prints the mean
end-point error against the scene's exact motion (pixels visible in the previous frame) and
the median wall and CPU time per frame (CPU time of the whole process, all threads), then the
ratios ours / DIS for the presets of the same name. The two run one after the other, not
interleaved: on a shared machine, compare the CPU times first.

DIS's flow `f` maps the current frame to the previous one (`I_prev(p + f) = I_cur(p)`), so
its backward motion in Interaxial's convention is `-f`.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

PRESETS = {"fast": cv2.DISOPTICAL_FLOW_PRESET_FAST, "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM}


def read_plane(path, width, height):
    return np.fromfile(path, dtype="<f4").reshape(height, width)


def dis_figures(folder, width, height, frames, rounds, preset):
    """Mean EPE and median wall/CPU ms per frame of DIS `preset` on the frames in `folder`."""
    images = [cv2.imread(str(folder / f"frame_{t}.pgm"), cv2.IMREAD_GRAYSCALE) for t in range(frames + 1)]
    dis = cv2.DISOpticalFlow_create(PRESETS[preset])
    walls, cpus, errors = [], [], []
    for round_index in range(rounds):
        for t in range(1, frames + 1):
            start, start_cpu = time.perf_counter(), time.process_time()
            flow = dis.calc(images[t], images[t - 1], None)
            walls.append(1e3 * (time.perf_counter() - start))
            cpus.append(1e3 * (time.process_time() - start_cpu))
            if round_index == 0:
                exact = [read_plane(folder / f"motion_{t}.{n}.f32", width, height) for n in ("x", "y", "visible")]
                visible = exact[2] != 0
                dx, dy = -flow[..., 0] - exact[0], -flow[..., 1] - exact[1]
                errors.append(float(np.hypot(dx, dy)[visible].mean()))
    return float(np.mean(errors)), float(np.median(walls)), float(np.median(cpus))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as out:
        out = Path(out)
        command = ["cargo", "bench", "--bench", "flow", "--", "--frames", str(args.frames),
                   "--rounds", str(args.rounds), "--write", str(out)]
        subprocess.run(command, cwd=root, check=True, stdout=sys.stderr)
        ours = json.loads((out / "ours.json").read_text())["ours"]
        rows = [dict(r, method="interaxial") for r in ours]
        for size in sorted({r["size"] for r in ours}, key=lambda s: -int(s.split("x")[0])):
            width, height = map(int, size.split("x"))
            for preset in PRESETS:
                epe, wall, cpu = dis_figures(out / size, width, height, args.frames, args.rounds, preset)
                rows.append({"size": size, "preset": preset, "method": "opencv-dis",
                             "epe": epe, "wall_ms": wall, "cpu_ms": cpu})
    print(f"cv2 {cv2.__version__}, {cv2.getNumThreads()} threads; frames 1..{args.frames}, {args.rounds} rounds")
    print(f"| size | method | preset | EPE (px) | wall ms/frame | CPU ms/frame |")
    print(f"|---|---|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['size']} | {r['method']} | {r['preset']} | {r['epe']:.3f} | {r['wall_ms']:.1f} | {r['cpu_ms']:.1f} |")
    print()
    print("| size | preset | EPE ours/DIS | wall ours/DIS | CPU ours/DIS |")
    print("|---|---|---:|---:|---:|")
    for r in rows:
        if r["method"] != "interaxial" or r["preset"] not in PRESETS:
            continue
        dis = next(d for d in rows if d["method"] == "opencv-dis" and d["size"] == r["size"]
                   and d["preset"] == r["preset"])
        print(f"| {r['size']} | {r['preset']} | {r['epe'] / dis['epe']:.2f} | "
              f"{r['wall_ms'] / dis['wall_ms']:.2f} | {r['cpu_ms'] / dis['cpu_ms']:.2f} |")


if __name__ == "__main__":
    main()
