#!/usr/bin/env python3
"""Checks openfx-misc's stereo, time and alpha plugins through `interaxial run`, numerically.

    scripts/openfx_misc_check.py BUNDLE_FOLDER [DATA_FOLDER]

BUNDLE_FOLDER holds Misc.ofx.bundle (openfx-misc's Misc/Linux-64-release); DATA_FOLDER is the
shared data folder (default: ../shared/data beside the checkout), for the Middlebury Art pair
(view1 as the left view, view5 as the right), OpenEXR's Beachball (frame 1 as a pair, its eight
frames as a sequence of the left view), a five-frame sequence of the Art views, and an RGBA
image made here (Premult, Unpremult).
The `interaxial` binary is $INTERAXIAL, else the newer of target/release and target/debug.
Outputs and inputs are written as PFM (float RGB; EXR where alpha matters, compared less the
rounding of its pixel type) and compared with numpy; prints one line per check and exits 1
when one fails.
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
    built = [ROOT / "target" / profile / "interaxial" for profile in ("release", "debug")]
    built = [candidate for candidate in built if candidate.exists()]
    # The newer build: a stale release binary would check old code.
    return str(max(built, key=lambda c: c.stat().st_mtime)) if built else "interaxial"


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        channels = 3 if kind == b"PF" else 1
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(height, width, channels)[::-1]


def read_exr(path, names="RGB"):
    """Channels `names` of an EXR, and the largest rounding error its pixel type adds to values
    in [0, 1]."""
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = f.channels()
        rgb = np.stack([channels[c].pixels for c in names], axis=-1)
    rounding = 2.0**-11 if rgb.dtype == np.float16 else 0.0
    return rgb.astype(np.float32), rounding


def run(work, name, nodes, frames="1"):
    """Writes and runs one pipeline; `nodes` is TOML text. Returns the folder it ran in."""
    folder = work / name
    folder.mkdir()
    (folder / "graph.toml").write_text(f'frames = "{frames}"\nthreads = 1\n\n{nodes}')
    result = subprocess.run([binary(), "run", str(folder / "graph.toml")],
                            capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        raise RuntimeError(f"{name}: " + " / ".join(result.stderr.strip().splitlines()[-3:]))
    return folder


def fx(plugin, bundle, inputs, params=""):
    wires = "".join(f'{clip} = "{source}"\n' for clip, source in inputs.items())
    return f'[nodes.fx]\ntype = "ofx"\nplugin = "{plugin}"\npath = "{bundle}"\n{wires}{params}\n'


def read(name, path):
    return f'[nodes.{name}]\ntype = "read"\npath = "{path}"\n\n'


def write(name, image, path):
    return f'[nodes.{name}]\ntype = "write"\nimage = "{image}"\npath = "{path}"\n\n'


def pair_nodes(data):
    """The stereo pairs checked: `(name, nodes, left port, right port)`, each writing its
    views to left.pfm and right.pfm."""
    art = data / "middlebury" / "Art"
    beachball = data / "openexr" / "Beachball" / "singlepart.0001.exr"
    views = lambda left, right: write("wl", left, "left.pfm") + write("wr", right, "right.pfm")
    yield ("Art", read("left", art / "view1.png") + read("right", art / "view5.png")
           + views("left.image", "right.image"), "left.image", "right.image")
    yield ("Beachball", read("bb", beachball) + views("bb.left", "bb.right"), "bb.left", "bb.right")


def sequences(data, work):
    """The sequences checked: `(name, source nodes, port, frames)`. Art: five frames, frame n
    being Art's view n; Beachball: its eight stereo frames, left view."""
    art = data / "middlebury" / "Art"
    folder = work / "art_sequence"
    folder.mkdir()
    for n in range(1, 6):
        (folder / f"art.{n:04d}.png").symlink_to(art / f"view{n}.png")
    yield "Art", read("src", folder / "art.%04d.png"), "src.image", range(1, 6)
    beachball = data / "openexr" / "Beachball" / "singlepart.%04d.exr"
    yield "Beachball", read("src", beachball), "src.left", range(1, 9)


def error(a, b):
    if a.shape != b.shape:
        return f"shape {a.shape[1]}x{a.shape[0]} instead of {b.shape[1]}x{b.shape[0]}"
    return float(np.max(np.abs(a - b)))


def less_rounding(err, expected, rounding):
    """An EXR output's error less the rounding of its pixel type (relative to the values)."""
    if isinstance(err, str):
        return err
    return max(0.0, err - rounding * max(1.0, float(np.max(np.abs(expected)))))


def pair_checks(bundle, work, tag, nodes, left_port, right_port):
    misc = "net.sf.openfx."

    def outputs(plugin, params="", both=True):
        out = write("o", "fx.Output", "out.pfm")
        if both:
            out += write("or", "fx.Output_right", "out_right.pfm")
        return nodes + fx(plugin, bundle, {"Source": left_port, "Source_right": right_port}, params) + out

    def views(folder):
        return read_pfm(folder / "left.pfm"), read_pfm(folder / "right.pfm")

    f = run(work, f"{tag}_sidebyside", outputs(misc + "sideBySidePlugin", both=False))
    left, right = views(f)
    yield f"{tag} SideBySide: left|right, twice as wide", error(read_pfm(f / "out.pfm"),
                                                                np.concatenate([left, right], axis=1))

    for view, index in (("Left", 0), ("Right", 1)):
        f = run(work, f"{tag}_oneview_{view}", outputs(misc + "oneViewPlugin", f'view = "{view}"\n'))
        expected = views(f)[index]
        yield f"{tag} OneView {view}: both views = the {view.lower()} view", max(
            error(read_pfm(f / "out.pfm"), expected), error(read_pfm(f / "out_right.pfm"), expected))

    # Anaglyph's output is RGBA only, which PFM cannot hold: written as EXR, within its rounding.
    f = run(work, f"{tag}_anaglyph",
            outputs(misc + "anaglyphPlugin", both=False).replace('path = "out.pfm"', 'path = "out.exr"'))
    left, right = views(f)
    weights = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    expected = np.stack([left @ weights, right @ weights, right @ weights], axis=-1)
    out, rounding = read_exr(f / "out.exr")
    yield (f"{tag} Anaglyph: R = left luminance, G = B = right luminance (less EXR rounding)",
           less_rounding(error(out, expected), expected, rounding))

    f = run(work, f"{tag}_mixviews", outputs(misc + "mixViewsPlugin", "mix = 0.5\n"))
    left, right = views(f)
    expected = 0.5 * left + 0.5 * right
    yield f"{tag} MixViews mix 0.5: both views = the mean of the views", max(
        error(read_pfm(f / "out.pfm"), expected), error(read_pfm(f / "out_right.pfm"), expected))

    joined = (nodes + fx(misc + "joinViewsPlugin", bundle, {"Left": left_port, "Right": right_port})
              + write("o", "fx.Output", "out.pfm") + write("or", "fx.Output_right", "out_right.pfm"))
    f = run(work, f"{tag}_joinviews", joined)
    left, right = views(f)
    yield f"{tag} JoinViews: Output = Left input, Output_right = Right input", max(
        error(read_pfm(f / "out.pfm"), left), error(read_pfm(f / "out_right.pfm"), right))


def sequence_checks(bundle, work, tag, source, port, frames):
    misc = "net.sf.openfx."
    first, last = frames[0], frames[-1]
    span = f"{first}-{last}"
    f = run(work, f"{tag}_frames", source + write("ws", port, "src.%04d.pfm"), frames=span)
    frame = {n: read_pfm(f / f"src.{n:04d}.pfm") for n in frames}

    def each(name, params, expected):
        f = run(work, f"{tag}_{name}_{len(params)}", source + fx(misc + name, bundle, {"Source": port}, params)
                + write("o", "fx.Output", "out.%04d.pfm"), frames=span)
        return max(error(read_pfm(f / f"out.{n:04d}.pfm"), frame[expected(n)]) for n in frames)

    yield (f"{tag} FrameHold firstFrame {first}: frames {span} = frame {first}",
           each("FrameHold", f"firstFrame = {first}\n", lambda n: first))
    # The default holds frame 0, before the sequence: the host serves its first frame (clamped).
    yield (f"{tag} FrameHold defaults (frame 0): frames {span} = frame {first}",
           each("FrameHold", "", lambda n: first))
    yield (f"{tag} TimeOffset 1: frame n = input frame n - 1, frame {first} = frame {first} (clamped)",
           each("timeOffset", "timeOffset = 1\n", lambda n: max(first, n - 1)))
    yield (f"{tag} Retime defaults (speed 1): frame n = input frame n",
           each("Retime", "", lambda n: n))
    # The source frame is the speed integrated from the start of the clip's frame range, so a
    # reversed input maps the range onto itself backwards: the host's clip range must be right.
    yield (f"{tag} Retime reverseInput: frame n = input frame {first} + {last} - n",
           each("Retime", "reverseInput = true\n", lambda n: first + last - n))
    # Gain 0 makes the slit a constant: every pixel takes the frame at the offset, relative to n.
    yield (f"{tag} SlitScan gain 0, offset 0: frame n = input frame n",
           each("SlitScan", "retimeGain = 0.0\n", lambda n: n))
    yield (f"{tag} SlitScan gain 0, offset -2: frame n = input frame n - 2 (clamped)",
           each("SlitScan", "retimeGain = 0.0\nretimeOffset = -2.0\n", lambda n: max(first, n - 2)))


def write_png16(path, rgba):
    """Writes a 16-bit RGBA PNG of `rgba` (height × width × 4 floats in [0, 1])."""
    import struct
    import zlib
    height, width, _ = rgba.shape
    samples = np.round(rgba * 65535).astype(">u2")
    rows = b"".join(b"\0" + samples[y].tobytes() for y in range(height))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    header = struct.pack(">IIBBBBB", width, height, 16, 6, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows))
                     + chunk(b"IEND", b""))
    return samples.astype(np.float64) / 65535


def alpha_checks(bundle, work):
    """Premult and Unpremult with default settings on an RGBA image whose alpha runs from 0.25
    to 1 (16-bit PNG read as linear, so the input values are exact)."""
    height, width = 48, 64
    y, x = np.mgrid[0:height, 0:width]
    rgba = np.stack([x / (width - 1), y / (height - 1), np.full((height, width), 0.75),
                     0.25 + 0.75 * (x + y) / (width + height - 2)], axis=-1)
    image = write_png16(work / "rgba.png", rgba)
    colour, alpha = image[..., :3], image[..., 3:]
    for plugin, expected in (("Premult", colour * alpha), ("Unpremult", colour / alpha)):
        expected = np.concatenate([expected, alpha], axis=-1)
        nodes = (f'[nodes.src]\ntype = "read"\npath = "{work / "rgba.png"}"\ncolour_space = "linear"\n\n'
                 + fx("net.sf.openfx." + plugin, bundle, {"Source": "src.image"})
                 + write("o", "fx.Output", "out.exr"))
        f = run(work, plugin.lower(), nodes)
        out, rounding = read_exr(f / "out.exr", "RGBA")
        err = less_rounding(error(out, expected.astype(np.float32)), expected, rounding)
        yield f"{plugin} defaults on RGBA: colour {'×' if plugin == 'Premult' else '÷'} alpha, alpha kept (less EXR rounding)", err


def checks(bundle, data, work):
    for tag, nodes, left_port, right_port in pair_nodes(data):
        yield from pair_checks(bundle, work, tag, nodes, left_port, right_port)
    for tag, source, port, frames in sequences(data, work):
        yield from sequence_checks(bundle, work, tag, source, port, frames)
    yield from alpha_checks(bundle, work)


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
