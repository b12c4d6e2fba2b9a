#!/usr/bin/env python3
"""Checks the project's OpenFX plugin in MLT's `melt` (built with its `openfx` module), numerically.

    scripts/melt_check.py [DATA_FOLDER]

`melt` is $MELT, else the one on PATH (a melt installed under a prefix may need
LD_LIBRARY_PATH=PREFIX/lib). The plugin library is $INTERAXIAL_OFX_LIBRARY, else
target/release/libinteraxial_ofx.so (`cargo build --release -p interaxial-ofx`); it is bundled
into a temporary OFX_PLUGIN_PATH with `interaxial ofx bundle` ($INTERAXIAL, else target/release,
else target/debug). DATA_FOLDER is the shared data folder (default: ../shared/data beside the
checkout), for the Middlebury Art pair: view1 | view5 packed side by side (and top-bottom) into
one 8-bit frame, view3 the ground truth of the new view at alpha 0.5.

Checks, one line each (exit 1 when one fails):
- `melt -query filters` lists exactly the effects that run without host views (the packed-stereo
  Novel View) and prints no error or warning on start;
- melt without a filter writes the packed frame back unchanged (its PNG in/out is exact at 8 bits);
- the packed Novel View with its defaults keeps the left half bit for bit and its new view equals
  `interaxial synth --match` on the same pair up to 8-bit rounding; PSNRs against view3 printed;
- top-bottom packing gives the same new view;
- a bad parameter value is refused with a message naming the parameter.
PSNR is in linear light (sRGB decoded), as the project's own figures.
"""

import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path

import numpy as np

from openfx_misc_check import binary as interaxial

ROOT = Path(__file__).resolve().parent.parent
EFFECT = "openfx.org.interaxial.NovelViewPacked"
failures = []


def check(ok, text):
    print(("ok    " if ok else "FAIL  ") + text)
    if not ok:
        failures.append(text)


def read_png(path):
    """A non-interlaced 8/16-bit PNG as (int64 array height × width × channels, peak)."""
    data = Path(path).read_bytes()
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
    width, height, depth, colour, _, _, interlace = header
    assert interlace == 0 and depth in (8, 16), f"{path}: unsupported PNG {header}"
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    bpp = channels * depth // 8
    stride = width * bpp
    raw = zlib.decompress(b"".join(idat))
    out = bytearray(height * stride)
    prev = bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for x in range(stride) if kind else ():
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if kind == 1:
                p = a
            elif kind == 2:
                p = b
            elif kind == 3:
                p = (a + b) >> 1
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else b if pb <= pc else c
            line[x] = (line[x] + p) & 255
        out[y * stride:(y + 1) * stride] = line
        prev = line
    image = np.frombuffer(bytes(out), np.uint8 if depth == 8 else ">u2")
    return image.reshape(height, width, channels).astype(np.int64), (1 << depth) - 1


def write_png(path, image):
    """An 8-bit RGB PNG, unfiltered."""
    height, width, _ = image.shape
    rows = np.concatenate([np.zeros((height, 1), np.uint8), image.astype(np.uint8).reshape(height, -1)], 1)

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                           + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6)) + chunk(b"IEND", b""))


def linear(image, peak):
    v = image[..., :3] / peak
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def psnr(a, b):
    return 10 * np.log10(1 / np.mean((a - b) ** 2))


def profile(path, width, height):
    """An MLT profile of the frame's size (square pixels), so melt neither scales nor pads."""
    Path(path).write_text(
        f"description=packed stereo\nframe_rate_num=25\nframe_rate_den=1\nwidth={width}\n"
        f"height={height}\nprogressive=1\nsample_aspect_num=1\nsample_aspect_den=1\n"
        f"display_aspect_num={width}\ndisplay_aspect_den={height}\ncolorspace=709\n")


def melt(env, *args):
    result = subprocess.run([env["MELT"], *args], env=env, capture_output=True, text=True)
    return result.returncode, result.stdout + result.stderr


def render(env, work, frame, name, *filter_args):
    """One frame of `frame` through melt (with `filter_args`: a filter and its properties) to an
    8-bit PNG; real_time=0 renders it once, in the consumer's thread."""
    height, width, _ = frame.shape
    source, out, prof = work / f"{name}.in.png", work / f"{name}.png", work / f"{name}.profile"
    write_png(source, frame)
    profile(prof, width, height)
    status, log = melt(env, "-profile", str(prof), str(source), "in=0", "out=0", *filter_args,
                       "-consumer", f"avformat:{out}", "vcodec=png", "pix_fmt=rgb24", "update=1",
                       "real_time=0")
    image = read_png(out)[0] if status == 0 and out.exists() else None
    return image, log


def messages(log):
    """The lines of a melt log that are messages (of the openfx module, or any error)."""
    return [line for line in log.splitlines()
            if "[openfx]" in line or re.search(r"\b(error|failed)\b", line, re.IGNORECASE)]


def main():
    data = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT.parent / "shared" / "data")
    art = data / "middlebury" / "Art"
    library = Path(os.environ.get("INTERAXIAL_OFX_LIBRARY", ROOT / "target/release/libinteraxial_ofx.so"))
    env = dict(os.environ, MELT=os.environ.get("MELT") or shutil.which("melt") or "melt")
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        subprocess.run([interaxial(), "ofx", "bundle", "--out", str(work / "ofx"), "--library", str(library)],
                       check=True, capture_output=True)
        env["OFX_PLUGIN_PATH"] = str(work / "ofx")
        print(melt(env, "--version")[1].splitlines()[0])

        status, log = melt(env, "-query", "filters")
        listed = [line.strip()[2:] for line in log.splitlines() if "openfx.org.interaxial" in line]
        check(status == 0 and listed == [EFFECT], f"melt lists {listed}")
        check(not messages(log), f"no message on start: {messages(log)}")

        left, right, truth = (read_png(art / f"view{n}.png")[0] for n in (1, 5, 3))
        width = left.shape[1]
        packed = np.concatenate([left, right], 1)
        same, _ = render(env, work, packed, "identity")
        check(same is not None and np.array_equal(same, packed), "melt's PNG in/out is exact (no filter)")

        cli = work / "cli.png"
        subprocess.run([interaxial(), "synth", "--left", str(art / "view1.png"), "--right", str(art / "view5.png"),
                        "--match", "--alpha", "0.5", "--out", str(cli)], check=True, capture_output=True)
        reference, peak = read_png(cli)
        print(f"interaxial synth --match: {psnr(linear(reference, peak), linear(truth, 255)):.2f} dB against view3")

        out, log = render(env, work, packed, "packed", "-filter", EFFECT)
        check(out is not None and not messages(log), f"packed Novel View renders quietly: {messages(log)}")
        if out is None:
            return
        check(np.array_equal(out[:, :width], left), "left half is view1 bit for bit")
        new_view = out[:, width:]
        worst = np.abs(new_view / 255 - reference / peak).max() * 255
        check(worst <= 0.5 + 255 / peak, f"new view = interaxial synth up to 8-bit rounding (largest {worst:.2f}/255)")
        print(f"packed Novel View (colour_space auto = srgb in MLT): "
              f"{psnr(linear(new_view, 255), linear(truth, 255)):.2f} dB against view3")

        raw, _ = render(env, work, packed, "linear", "-filter", EFFECT, "colour_space=linear")
        if raw is not None:
            print(f"packed Novel View, colour_space=linear (code values taken as linear): "
                  f"{psnr(linear(raw[:, width:], 255), linear(truth, 255)):.2f} dB against view3")

        stacked = np.concatenate([left, right], 0)
        out, log = render(env, work, stacked, "top_bottom", "-filter", EFFECT, "packing=top_bottom")
        height = left.shape[0]
        check(out is not None and np.array_equal(out[height:], new_view) and np.array_equal(out[:height], left),
              f"top-bottom packing gives the same new view {messages(log)}")

        out, log = render(env, work, packed, "bad", "-filter", EFFECT, "max_disparity=lots")
        check(any("max_disparity" in line for line in messages(log)),
              f"a bad value is refused naming the parameter: {sorted(set(messages(log)))}")
    if failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
