#!/usr/bin/env python3
"""EXR and input I/O of Interaxial side by side with the OpenEXR library and OpenCV, in one run.

    python3 benches/exr_vs_openexr.py [--repeat N] [EXR ...]

Runs `cargo bench --bench exr_io` (see benches/exr_io.rs), which writes an HD RGBA half-float
frame in each common compression and the HD scene's PNG/PFM inputs into a temporary folder,
then, file by file and alternating with the libraries (`--rounds` times), times Interaxial's
read and write of them and of each EXR given. The libraries, on the same files: the OpenEXR library (Python `openexr` 3.x: `OpenEXR.File(path)` reads
every part and channel, `File.write` writes them back with the file's compression) and
OpenCV's `imread` (`opencv-python-headless`, libpng) on the inputs. Prints one table with the
ratios (Interaxial / library: below 1 is faster) and the sizes of both written files.

Needs `python3 -m pip install openexr opencv-python-headless numpy`.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import OpenEXR


def median_ms(repeat, work):
    """Median wall and CPU time (all threads of this process) of `repeat` runs, in ms."""
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        work()
        wall.append((time.perf_counter() - start) * 1e3)
        cpu.append((time.process_time() - start_cpu) * 1e3)
    return statistics.median(wall), statistics.median(cpu)


def openexr_times(path, out, repeat):
    """The OpenEXR library's read and write times, and the written file's size."""

    def read():
        with OpenEXR.File(path, separate_channels=True) as exr:
            for part in exr.parts:
                for channel in part.channels.values():
                    channel.pixels.shape  # the decoded pixels are there

    read_ms = median_ms(repeat, read)
    exr = OpenEXR.File(path, separate_channels=True)
    write_ms = median_ms(repeat, lambda: exr.write(out))
    return {"read": read_ms, "write": write_ms, "bytes": os.path.getsize(out)}


def opencv_times(path, repeat):
    import cv2

    return {"read": median_ms(repeat, lambda: cv2.imread(path, cv2.IMREAD_UNCHANGED))}


def interaxial(folder, repeat, files, prepare=False):
    command = ["cargo", "bench", "--quiet", "--bench", "exr_io", "--", "--dir", folder,
               "--repeat", str(repeat), *(["--prepare"] if prepare else []), *files]
    output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in output.splitlines() if line.startswith("{")]


def ours(path, folder, repeat):
    """Interaxial's times for one file, in the same shape as the library's."""
    row = interaxial(folder, repeat, [path])[0]
    times = {"read": (row["read_ms"], row["read_cpu_ms"])}
    if row["kind"] == "exr":
        times.update(write=(row["write_ms"], row["write_cpu_ms"]), bytes=row["out_bytes"],
                     compression=row["compression"])
    return times


def median_over_rounds(rounds):
    """Each field's median over rounds (times are (wall, cpu) pairs)."""
    merged = {}
    for key, value in rounds[0].items():
        if isinstance(value, tuple):
            merged[key] = tuple(statistics.median(r[key][i] for r in rounds) for i in range(2))
        else:
            merged[key] = value
    return merged


def cells(ours_ms, theirs_ms):
    (wall, cpu), (their_wall, their_cpu) = ours_ms, theirs_ms
    return (f"{wall:.1f} ms | {their_wall:.1f} ms | **{wall / their_wall:.2f}** "
            f"| {cpu / their_cpu:.2f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs per measurement (median)")
    parser.add_argument("--rounds", type=int, default=3,
                        help="alternations of Interaxial and the library per file (median)")
    parser.add_argument("files", nargs="*", help="more EXR files (e.g. the Beachball frames)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        prepared = [r["path"] for r in interaxial(folder, 1, [], prepare=True)]
        files = prepared + [os.path.abspath(f) for f in args.files]
        exr_rows, input_rows = [], []
        for path in files:
            is_exr = path.endswith(".exr")
            theirs_out = os.path.join(folder, "openexr_" + os.path.basename(path))
            mine, theirs = [], []
            for _ in range(args.rounds):
                mine.append(ours(path, folder, args.repeat))
                theirs.append(openexr_times(path, theirs_out, args.repeat) if is_exr
                              else opencv_times(path, args.repeat))
            row = (os.path.basename(path), median_over_rounds(mine), median_over_rounds(theirs))
            (exr_rows if is_exr else input_rows).append(row)
        print("Ratios are Interaxial / library (below 1: Interaxial is faster); "
              "wall-time ratios in bold, CPU-time ratios (all threads) after them.\n")
        print("| file | compression | read ours | read OpenEXR | ratio | CPU ratio "
              "| write ours | write OpenEXR | ratio | CPU ratio | size ours | size OpenEXR |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for name, mine, theirs in exr_rows:
            print(f"| {name} | {mine['compression']} | {cells(mine['read'], theirs['read'])} "
                  f"| {cells(mine['write'], theirs['write'])} "
                  f"| {mine['bytes'] / 1e6:.2f} MB | {theirs['bytes'] / 1e6:.2f} MB |")
        if input_rows:
            print("\n| input | read ours | OpenCV imread | ratio | CPU ratio |")
            print("|---|---:|---:|---:|---:|")
            for name, mine, theirs in input_rows:
                print(f"| {name} | {cells(mine['read'], theirs['read'])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
