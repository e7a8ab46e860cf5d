"""Hostile files against graspfind_cli (issue 17): its peak memory, time, exit status and stderr.

    python bench/hostile_files.py [--cli PATH] [--out DIR] [--full-bombs]

Writes every file of hostile_files() (decompression bombs and headers declaring huge sizes,
truncated files, wrong bit depths, corrupt headers, sizes inside the budget with almost no data)
to DIR (a temporary folder by default), runs the CLI on each under GNU time and prints a row per
file: its size, the CLI's peak resident memory, its seconds, exit status and stderr line count.
The target: under 200 MB and 2 s for every file under 1 MB; exit status 2 and one line for every
bad file (`expect` 2), exit 0 for the two valid ones. --full-bombs writes the complete 777 KB
20000 x 20000 PNG of zeros instead of its header.

tests/python/test_hostile_files.py asserts the same on every file; tests/fuzz/make_corpus.py
takes the PNG, TIFF and .npy ones as seeds.
"""

from __future__ import annotations

import argparse
import io
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np


def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_ihdr(width, height, bit_depth=16, colour_type=0):
    return png_chunk(b"IHDR", struct.pack(">II", width, height) + bytes([bit_depth, colour_type, 0, 0, 0]))


def png_declaring(width, height, body=b"", bit_depth=16, colour_type=0):
    """A PNG signature and IHDR declaring width x height, then `body`: no image data."""
    return b"\x89PNG\r\n\x1a\n" + png_ihdr(width, height, bit_depth, colour_type) + body


def zeros_png(width, height):
    """A complete, valid 16-bit grey PNG of zeros, compressed row by row (a real decompression bomb)."""
    packer = zlib.compressobj(9)
    row = bytes(1 + 2 * width)
    idat = b"".join(packer.compress(row) for _ in range(height)) + packer.flush()
    return png_declaring(width, height, png_chunk(b"IDAT", idat) + png_chunk(b"IEND", b""))


def noisy_rows_png(width, height, pad_to=None):
    """A valid 16-bit grey PNG whose rows are one row of depth noise (0.9 m +- 4 mm) repeated:
    noisy enough that find_grasp fills and smooths it (all its planes), yet it compresses
    a thousandfold. pad_to: the file's size, made up by a private ancillary chunk of zeros."""
    row = b"\0" + (900 + np.random.default_rng(0).integers(-4, 5, width)).astype(">u2").tobytes()
    packer = zlib.compressobj(9)
    idat = b"".join(packer.compress(row) for _ in range(height)) + packer.flush()
    head, body = png_declaring(width, height), png_chunk(b"IDAT", idat) + png_chunk(b"IEND", b"")
    if pad_to:
        head += png_chunk(b"pdGF", bytes(pad_to - len(head) - len(body) - 12))
    return head + body


def tiff_declaring(width, height, bits=32, strip_offset=None, extra=b""):
    """A little-endian TIFF whose one directory declares width x height float pixels in one
    uncompressed strip at strip_offset (by default just past the directory, where `extra` is)."""
    entries = [(256, 4, width), (257, 4, height), (258, 3, bits), (259, 3, 1), (262, 3, 1), (273, 4, 0)]
    entries += [(277, 3, 1), (278, 4, height), (279, 4, width * height * bits // 8), (339, 3, 3)]
    directory_end = 8 + 2 + 12 * len(entries) + 4
    entries[5] = (273, 4, directory_end if strip_offset is None else strip_offset)
    out = b"II*\0" + struct.pack("<IH", 8, len(entries))
    for tag, kind, value in entries:
        value_bytes = struct.pack("<HH", value, 0) if kind == 3 else struct.pack("<I", value)  # SHORT, LONG
        out += struct.pack("<HHI", tag, kind, 1) + value_bytes
    return out + b"\0\0\0\0" + extra


def npy_header(shape, descr="<f4"):
    """A .npy header declaring `shape`, with no data after it."""
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, {"descr": descr, "fortran_order": False, "shape": shape})
    return out.getvalue()


def npy_bytes(array):
    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


def hostile_files(full_bombs=False):
    """{name: (bytes, expected exit status)}: every one under 1 MB."""
    small = zeros_png(1920, 1200)  # 2.3 megapixels from a few KB: inside the bomb rule's floor
    depth = np.full((120, 160), 0.9, np.float32)
    depth[40:80, 50:110] = 0.85
    valid_tiff = tiff_declaring(160, 120, extra=depth.tobytes())
    valid_npy = npy_bytes(depth)
    eight_bit = png_declaring(64, 48, bit_depth=8)
    eight_bit = eight_bit + png_chunk(b"IDAT", zlib.compress(bytes(65 * 48))) + png_chunk(b"IEND", b"")
    files = {
        # Bombs: headers declaring more than the pixel budget or than the bomb rule allows.
        "bomb_20000x20000.png": (zeros_png(20000, 20000) if full_bombs else png_declaring(20000, 20000), 2),
        "bomb_32767x32767.png": (png_declaring(32767, 32767, bytes(1000)), 2),
        "bomb_4000x4000_zeros.png": (zeros_png(4000, 4000), 2),
        "bomb_2400x2400_zeros.png": (zeros_png(2400, 2400), 2),
        "bomb_2500x2500_noisy_rows.png": (noisy_rows_png(2500, 2500), 2),
        "bomb_2800x2800_noisy_rows_padded.png": (noisy_rows_png(2800, 2800, pad_to=999_000), 2),
        "bomb_65500x65500.jpg": (b"\xff\xd8\xff\xc0\x00\x11\x08" + struct.pack(">HH", 65500, 65500) + bytes(12), 2),
        "bomb_32767x32767.tiff": (tiff_declaring(32767, 32767), 2),
        "bomb_30000x30000.npy": (npy_header((30000, 30000)) + bytes(100), 2),
        "bomb_32767x32767_u2.npy": (npy_header((32767, 32767), "<u2"), 2),
        # Inside the budget and the bomb rule, with almost no data: refused once read, never allocated large.
        "declares_1400x1400_no_data.png": (png_declaring(1400, 1400, png_chunk(b"IEND", b"")), 2),
        "declares_1400x1400_strip_past_end.tiff": (tiff_declaring(1400, 1400, strip_offset=1 << 30), 2),
        "declares_1400x1400_no_data.npy": (npy_header((1400, 1400)) + bytes(100), 2),
        # Truncated.
        "truncated_zeros.png": (small[: len(small) // 2], 2),
        "truncated_ihdr.png": (png_declaring(640, 480)[:20], 2),
        "truncated.tiff": (valid_tiff[:300], 2),
        "truncated_directory.tiff": (valid_tiff[:40], 2),
        "truncated.npy": (valid_npy[:-100], 2),
        "truncated_header.npy": (valid_npy[:30], 2),
        # Wrong bit depths and channels.
        "eight_bit_depth.png": (eight_bit, 2),
        "bit_depth_3.png": (png_declaring(64, 48, png_chunk(b"IEND", b""), bit_depth=3), 2),
        "sixteen_bit_rgb.png": (png_declaring(64, 48, png_chunk(b"IEND", b""), colour_type=2), 2),
        "int8.npy": (npy_bytes(np.zeros((48, 64), np.int8)), 2),
        "complex64.npy": (npy_bytes(np.zeros((48, 64), np.complex64)), 2),
        "three_dimensional.npy": (npy_bytes(np.zeros((4, 48, 64), np.float32)), 2),
        # Corrupt headers.
        "zero_width.png": (png_declaring(0, 480, png_chunk(b"IEND", b"")), 2),
        "no_ihdr.png": (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IEND", b""), 2),
        "directory_past_end.tiff": (b"II*\0" + struct.pack("<I", 1 << 30), 2),
        "directory_of_60000_entries.tiff": (b"II*\0" + struct.pack("<IH", 8, 60000) + bytes(64), 2),
        "bad_dict.npy": (b"\x93NUMPY\x01\x00\x20\x00{'descr': '<f4', 'shape': (}   \n", 2),
        "negative_shape.npy": (
            b"\x93NUMPY\x01\x00\x36\x00{'descr': '<f4', 'fortran_order': False, 'shape': (-1, 4)}\n",
            2,
        ),
        "empty.png": (b"", 2),
        "garbage.png": (bytes(range(256)) * 4, 2),
        # Valid: decoded, and they must stay inside the same figures.
        "valid_zeros_1920x1200.png": (small, 0),
        "valid_noisy_rows_1920x1200.png": (noisy_rows_png(1920, 1200), 0),
        "valid_box.tiff": (valid_tiff, 0),
    }
    return files


# What the one stderr line must say about each bad file (after its path).
MESSAGES = {
    "bomb_20000x20000.png": "PNG declares 20000 x 20000 = 400000000 pixels, over the pixel budget of 50000000",
    "bomb_32767x32767.png": "PNG declares 32767 x 32767 = 1073676289 pixels, over the pixel budget",
    "bomb_4000x4000_zeros.png": "PNG declares 4000 x 4000 pixels, 701 MiB to decode and search from a file of 31179",
    "bomb_2400x2400_zeros.png": "PNG declares 2400 x 2400 pixels, 252 MiB to decode and search",
    "bomb_2500x2500_noisy_rows.png": "PNG declares 2500 x 2500 pixels, 274 MiB to decode and search",
    "bomb_2800x2800_noisy_rows_padded.png": "from a file of 999000 bytes: refused as a decompression bomb",
    "bomb_65500x65500.jpg": "JPEG declares 65500 x 65500 = 4290250000 pixels, over the pixel budget",
    "bomb_32767x32767.tiff": "TIFF declares 32767 x 32767 = 1073676289 pixels, over the pixel budget",
    "bomb_30000x30000.npy": ".npy declares 30000 x 30000 = 900000000 pixels, over the pixel budget",
    "bomb_32767x32767_u2.npy": ".npy declares 32767 x 32767 = 1073676289 pixels, over the pixel budget",
    "declares_1400x1400_no_data.png": "cannot be read as an image",
    "declares_1400x1400_strip_past_end.tiff": "cannot be read as an image",
    "declares_1400x1400_no_data.npy": "data is 100 bytes but shape (1400, 1400) of '<f4' needs 7840000",
    "truncated_zeros.png": "cannot be read as an image",
    "truncated_ihdr.png": "truncated or malformed PNG header (no IHDR)",
    "truncated.tiff": "cannot be read as an image",
    "truncated_directory.tiff": "truncated TIFF image directory",
    "truncated.npy": "data is 76700 bytes but shape (120, 160) of '<f4' needs 76800",
    "truncated_header.npy": "truncated .npy header",
    "eight_bit_depth.png": "8-bit image cannot be depth",
    "bit_depth_3.png": "cannot be read as an image",
    "sixteen_bit_rgb.png": "cannot be read as an image",
    "int8.npy": "unsupported dtype '|i1'",
    "complex64.npy": "unsupported dtype '<c8'",
    "three_dimensional.npy": "shape (4, 48, 64) is not 2-D",
    "zero_width.png": "malformed PNG header: declares 0 x 480 pixels",
    "no_ihdr.png": "truncated or malformed PNG header (no IHDR)",
    "directory_past_end.tiff": "truncated TIFF (no image directory)",
    "directory_of_60000_entries.tiff": "malformed TIFF image directory (60000 entries)",
    "bad_dict.npy": "malformed .npy header",
    "negative_shape.npy": "malformed .npy header",
    "empty.png": "not an image graspfind reads",
    "garbage.png": "not an image graspfind reads",
}


def write_hostile_files(folder, full_bombs=False):
    """Writes hostile_files() into `folder`: [(path, expected exit status)]."""
    folder = Path(folder)
    written = []
    for name, (data, expect) in hostile_files(full_bombs).items():
        (folder / name).write_bytes(data)
        written.append((folder / name, expect))
    return written


def find_cli():
    """graspfind_cli: $GRASPFIND_CLI, else on PATH; None when neither."""
    path = os.environ.get("GRASPFIND_CLI") or shutil.which("graspfind_cli")
    return path if path and os.path.isfile(path) and os.access(path, os.X_OK) else None


def run_measured(cli, *args):
    """(completed run, peak resident MB (10^6 bytes) of the CLI's process, seconds). GNU time reports the peak
    (ru_maxrss) of the process it starts itself: a child forked straight from a large Python
    process counts the parent's pages until it execs."""
    start = time.monotonic()
    with tempfile.NamedTemporaryFile("r") as peak:
        result = subprocess.run(
            ["/usr/bin/time", "-f", "%M", "-o", peak.name, cli, *map(str, args)], capture_output=True, text=True
        )
        peak_kib = int(peak.read().split()[-1])
    return result, peak_kib * 1024 / 1e6, time.monotonic() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", default=find_cli(), help="graspfind_cli (default: $GRASPFIND_CLI or PATH)")
    parser.add_argument("--out", help="where to write the files (default: a temporary folder)")
    parser.add_argument("--full-bombs", action="store_true", help="the complete 20000 x 20000 PNG of zeros")
    args = parser.parse_args(argv)
    if not args.cli:
        parser.error("graspfind_cli not found: pip install . or give --cli")
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(args.out or scratch)
        folder.mkdir(parents=True, exist_ok=True)
        print(f"{'file':<40} {'bytes':>8} {'peak MB':>8} {'seconds':>7} {'exit':>4} {'want':>4} {'lines':>5}")
        missed = []
        for path, expect in write_hostile_files(folder, args.full_bombs):
            result, peak_mb, seconds = run_measured(args.cli, path)
            lines = len(result.stderr.splitlines())
            size = path.stat().st_size
            print(
                f"{path.name:<40} {size:8d} {peak_mb:8.1f} {seconds:7.2f} {result.returncode:4d} {expect:4d} {lines:5d}"
            )
            if peak_mb >= 200 or seconds >= 2 or result.returncode != expect or lines != (expect == 2):
                missed.append(path.name)
        print(f"\n{len(missed)} file(s) missed the targets (200 MB, 2 s, exit status, one line): {missed}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
