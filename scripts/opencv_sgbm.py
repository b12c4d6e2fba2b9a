#!/usr/bin/env python3
"""OpenCV StereoSGBM's disparity maps for the scenes of a Middlebury-layout folder, written in
the layout `interaxial eval --disparities-from` reads, so the peer row of the README's quality
table is one command away:

    python3 -m pip install opencv-python-headless numpy
    python3 scripts/opencv_sgbm.py --data ../shared/data/middlebury --out opencv-sgbm
    cargo run --release -- eval --data ../shared/data/middlebury --alpha 0.5 --disparities-from opencv-sgbm

Settings (the matcher most pipelines reach for): HH mode, 5x5 blocks, P1 = 8*3*25,
P2 = 32*3*25, uniqueness 10, speckle window 100 / range 2, the other parameters OpenCV's
defaults. The search covers 0 to the scene's ground-truth maximum rounded up to a multiple of
16 (the range Middlebury publishes with a scene; OpenCV needs one). The right view's map is
the same matcher on the mirrored pair (right view mirrored as the left), mirrored back.
Unmatched pixels are written as NaN (unknown), which eval fills along the scanline as it does
the ground truth's holes.

`--wls` applies OpenCV's WLS disparity filter (lambda 8000, sigma 1.5) with its right matcher;
it needs `opencv-contrib-python-headless` (the `cv2.ximgproc` module).

Output: `<out>/<Scene>/<left>_<right>/left.pfm`, `right.pfm` (one-channel PFM, disparity in
pixels, x_right = x_left - d and x_left = x_right + d) and `match_ms.txt` (milliseconds for
both maps).
"""

import argparse
import math
import sys
import time
from pathlib import Path

import cv2
import numpy as np

P1 = 8 * 3 * 25
P2 = 32 * 3 * 25
WLS_LAMBDA = 8000.0
WLS_SIGMA = 1.5


def read_index(data):
    """The scenes of `data/scenes.tsv` with a right disparity map and a ground-truth view."""
    lines = (data / "scenes.tsv").read_text().splitlines()[1:]
    scenes = []
    for line in lines:
        fields = line.split("\t")
        if len(fields) < 10 or fields[7] == "-" or "@" not in fields[9]:
            continue
        scenes.append(
            {
                "name": fields[0],
                "left": data / fields[0] / fields[4],
                "right": data / fields[0] / fields[5],
                "disp_left": data / fields[0] / fields[6],
                "divisor": float(fields[8]),
            }
        )
    return scenes


def read(path, flags=cv2.IMREAD_COLOR):
    image = cv2.imread(str(path), flags)
    if image is None:
        sys.exit(f"cannot read {path}")
    return image


def search_range(scene):
    """0 to the ground truth's largest disparity rounded up to a multiple of 16."""
    truth = read(scene["disp_left"], cv2.IMREAD_UNCHANGED).astype(np.float32) / scene["divisor"]
    return max(16, 16 * math.ceil(float(truth.max()) / 16))


def matcher(num_disparities):
    return cv2.StereoSGBM_create(
        minDisparity=0,
        numDisparities=num_disparities,
        blockSize=5,
        P1=P1,
        P2=P2,
        uniquenessRatio=10,
        speckleWindowSize=100,
        speckleRange=2,
        mode=cv2.STEREO_SGBM_MODE_HH,
    )


def left_map(left, right, num_disparities, wls):
    """The left view's disparity in pixels (NaN = unmatched)."""
    sgbm = matcher(num_disparities)
    raw = sgbm.compute(left, right)
    if wls:
        right_matcher = cv2.ximgproc.createRightMatcher(sgbm)
        raw_right = right_matcher.compute(right, left)
        wls_filter = cv2.ximgproc.createDisparityWLSFilter(sgbm)
        wls_filter.setLambda(WLS_LAMBDA)
        wls_filter.setSigmaColor(WLS_SIGMA)
        raw = wls_filter.filter(raw, left, disparity_map_right=raw_right)
    disparity = raw.astype(np.float32) / 16.0
    disparity[raw < 0] = np.nan
    return disparity


def write_pfm(path, plane):
    """A one-channel little-endian PFM, bottom row first as the format requires."""
    height, width = plane.shape
    with open(path, "wb") as file:
        file.write(f"Pf\n{width} {height}\n-1.0\n".encode("ascii"))
        file.write(np.flipud(plane).astype("<f4").tobytes())


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, required=True, help="folder with scenes.tsv")
    parser.add_argument("--out", type=Path, required=True, help="folder for the maps")
    parser.add_argument("--scenes", default="", help="comma-separated scene names (default: all)")
    parser.add_argument("--wls", action="store_true", help="apply the WLS filter (opencv-contrib)")
    args = parser.parse_args()
    if args.wls and not hasattr(cv2, "ximgproc"):
        sys.exit("--wls needs cv2.ximgproc: pip install opencv-contrib-python-headless")
    wanted = {name for name in args.scenes.split(",") if name}
    for scene in read_index(args.data):
        if wanted and scene["name"] not in wanted:
            continue
        left, right = read(scene["left"]), read(scene["right"])
        num_disparities = search_range(scene)
        start = time.perf_counter()
        disparity_left = left_map(left, right, num_disparities, args.wls)
        mirrored = left_map(cv2.flip(right, 1), cv2.flip(left, 1), num_disparities, args.wls)
        disparity_right = np.fliplr(mirrored)
        elapsed_ms = (time.perf_counter() - start) * 1e3
        folder = args.out / scene["name"] / f"{scene['left'].stem}_{scene['right'].stem}"
        folder.mkdir(parents=True, exist_ok=True)
        write_pfm(folder / "left.pfm", disparity_left)
        write_pfm(folder / "right.pfm", disparity_right)
        (folder / "match_ms.txt").write_text(f"{elapsed_ms:.1f}\n")
        print(f"{scene['name']:<12} 0..{num_disparities} px, {elapsed_ms:.0f} ms", file=sys.stderr)


if __name__ == "__main__":
    main()
