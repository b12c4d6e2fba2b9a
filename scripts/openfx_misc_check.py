#!/usr/bin/env python3
"""Checks openfx-misc's stereo and time plugins through `interaxial run`, numerically.

    scripts/openfx_misc_check.py BUNDLE_FOLDER [DATA_FOLDER]

BUNDLE_FOLDER holds Misc.ofx.bundle (openfx-misc's Misc/Linux-64-release); DATA_FOLDER is the
shared data folder (default: ../shared/data beside the checkout), for the Middlebury Art pair
(view1 as the left view, view5 as the right) and a five-frame sequence of the Art views.
The `interaxial` binary is $INTERAXIAL, else target/release, else target/debug. Every output
and input is written as PFM (float RGB) and compared with numpy; prints one line per check and
exits 1 when one fails.
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
# Half-float-free paths (PNG in, PFM out): the only rounding is float32 arithmetic.
TOLERANCE = 1e-5


def binary():
    if os.environ.get("INTERAXIAL"):
        return os.environ["INTERAXIAL"]
    for profile in ("release", "debug"):
        candidate = ROOT / "target" / profile / "interaxial"
        if candidate.exists():
            return str(candidate)
    return "interaxial"


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        channels = 3 if kind == b"PF" else 1
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(height, width, channels)[::-1]


def read_exr(path):
    """RGB of an EXR, and the largest rounding error its pixel type adds to values in [0, 1]."""
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = f.channels()
        rgb = np.stack([channels[c].pixels for c in "RGB"], axis=-1)
    rounding = 2.0**-11 if rgb.dtype == np.float16 else 0.0
    return rgb.astype(np.float32), rounding


def run(work, name, nodes, frames="1", extra=()):
    """Writes and runs one pipeline; `nodes` is TOML text. Returns the folder it ran in."""
    folder = work / name
    folder.mkdir()
    (folder / "graph.toml").write_text(f'frames = "{frames}"\nthreads = 1\n\n{nodes}')
    result = subprocess.run([binary(), "run", str(folder / "graph.toml"), *extra],
                            capture_output=True, text=True, timeout=300)
    # With --keep-going a frame the plugin cannot render (TimeOffset's first) is left out.
    if result.returncode != 0 and "--keep-going" not in extra:
        raise RuntimeError(f"{name}: " + " / ".join(result.stderr.strip().splitlines()[-3:]))
    return folder


def fx(plugin, bundle, inputs, params=""):
    wires = "".join(f'{clip} = "{source}"\n' for clip, source in inputs.items())
    return f'[nodes.fx]\ntype = "ofx"\nplugin = "{plugin}"\npath = "{bundle}"\n{wires}{params}\n'


def read(name, path):
    return f'[nodes.{name}]\ntype = "read"\npath = "{path}"\n\n'


def write(name, image, path):
    return f'[nodes.{name}]\ntype = "write"\nimage = "{image}"\npath = "{path}"\n\n'


def stereo_nodes(art):
    return (read("left", art / "view1.png") + read("right", art / "view5.png")
            + write("wl", "left.image", "left.pfm") + write("wr", "right.image", "right.pfm"))


def stereo_outputs(bundle, art, plugin, params="", both=True):
    out = write("o", "fx.Output", "out.pfm")
    if both:
        out += write("or", "fx.Output_right", "out_right.pfm")
    return stereo_nodes(art) + fx(plugin, bundle, {"Source": "left.image",
                                                   "Source_right": "right.image"}, params) + out


def error(a, b):
    if a.shape != b.shape:
        return f"shape {a.shape[1]}x{a.shape[0]} instead of {b.shape[1]}x{b.shape[0]}"
    return float(np.max(np.abs(a - b)))


def checks(bundle, data, work):
    art = data / "middlebury" / "Art"
    misc = "net.sf.openfx."

    def views(folder):
        return read_pfm(folder / "left.pfm"), read_pfm(folder / "right.pfm")

    f = run(work, "sidebyside", stereo_outputs(bundle, art, misc + "sideBySidePlugin", both=False))
    left, right = views(f)
    yield "SideBySide: left|right, twice as wide", error(read_pfm(f / "out.pfm"),
                                                          np.concatenate([left, right], axis=1))

    for view, index in (("Left", 0), ("Right", 1)):
        f = run(work, f"oneview_{view}", stereo_outputs(
            bundle, art, misc + "oneViewPlugin", f'view = "{view}"\n'))
        expected = views(f)[index]
        yield f"OneView {view}: both views = the {view.lower()} view", max(
            error(read_pfm(f / "out.pfm"), expected), error(read_pfm(f / "out_right.pfm"), expected))

    # Anaglyph's output is RGBA only, which PFM cannot hold: written as EXR, within its rounding.
    nodes = stereo_outputs(bundle, art, misc + "anaglyphPlugin", both=False)
    f = run(work, "anaglyph", nodes.replace('path = "out.pfm"', 'path = "out.exr"'))
    left, right = views(f)
    weights = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    expected = np.stack([left @ weights, right @ weights, right @ weights], axis=-1)
    out, rounding = read_exr(f / "out.exr")
    err = error(out, expected)
    yield "Anaglyph: R = left luminance, G = B = right luminance (less EXR rounding)", (
        err if isinstance(err, str) else max(0.0, err - rounding))

    f = run(work, "mixviews", stereo_outputs(bundle, art, misc + "mixViewsPlugin", "mix = 0.5\n"))
    left, right = views(f)
    expected = 0.5 * left + 0.5 * right
    yield "MixViews mix 0.5: both views = the mean of the views", max(
        error(read_pfm(f / "out.pfm"), expected), error(read_pfm(f / "out_right.pfm"), expected))

    nodes = (stereo_nodes(art) + fx(misc + "joinViewsPlugin", bundle,
                                   {"Left": "left.image", "Right": "right.image"})
             + write("o", "fx.Output", "out.pfm") + write("or", "fx.Output_right", "out_right.pfm"))
    f = run(work, "joinviews", nodes)
    left, right = views(f)
    yield "JoinViews: Output = Left input, Output_right = Right input", max(
        error(read_pfm(f / "out.pfm"), left), error(read_pfm(f / "out_right.pfm"), right))

    # A five-frame sequence: frame n is Art's view n.
    sequence = work / "sequence"
    sequence.mkdir()
    for n in range(1, 6):
        (sequence / f"art.{n:04d}.png").symlink_to(art / f"view{n}.png")
    source = read("src", sequence / "art.%04d.png")
    frames = run(work, "frames", source + write("ws", "src.image", "src.%04d.pfm"), frames="1-5")
    frame = {n: read_pfm(frames / f"src.{n:04d}.pfm") for n in range(1, 6)}

    f = run(work, "framehold", source + fx(misc + "FrameHold", bundle, {"Source": "src.image"},
                                           "firstFrame = 1\n")
            + write("o", "fx.Output", "out.%04d.pfm"), frames="1-5")
    yield "FrameHold firstFrame 1: frames 1-5 = frame 1", max(
        error(read_pfm(f / f"out.{n:04d}.pfm"), frame[1]) for n in range(1, 6))

    f = run(work, "timeoffset", source + fx(misc + "timeOffset", bundle, {"Source": "src.image"},
                                            "timeOffset = 1\n")
            + write("o", "fx.Output", "out.%04d.pfm"), frames="1-5", extra=["--keep-going"])
    yield "TimeOffset 1: frame n = input frame n - 1 (n = 2..5)", max(
        error(read_pfm(f / f"out.{n:04d}.pfm"), frame[n - 1])
        for n in range(2, 6))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    bundle = Path(sys.argv[1]).resolve()
    data = Path(sys.argv[2] if len(sys.argv) > 2 else ROOT.parent / "shared" / "data").resolve()
    failed = 0
    with tempfile.TemporaryDirectory() as work:
        try:
            for name, err in checks(bundle, data, Path(work)):
                ok = not isinstance(err, str) and err <= TOLERANCE
                failed += not ok
                print(f"{'ok  ' if ok else 'FAIL'} {name}: max error {err}")
        except RuntimeError as e:
            failed += 1
            print(f"FAIL {e}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
