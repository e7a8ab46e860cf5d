"""Writes the seed corpora in tests/fuzz/corpus/ (run once; the files are committed).

fuzz_find_grasp's byte layout is described at the top of fuzz_find_grasp.cpp.
"""

import importlib.util
import io
import json
import pathlib
import zlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent


def frame(rows, cols, flags, n_best=8, object_test=0, fx=150, fy=5, c=0x88, boxes=(), rgb_box=1):
    """Header, then one depth byte per pixel (150: 0.9 m table, 100: 0.7 m box), then palette bytes."""
    head = bytes([rows - 1, cols - 1, flags, n_best, object_test, fx, fy, c] + [0] * 8)
    depth = np.full((rows, cols), 150, np.uint8)
    colour = np.full((rows, cols), 3, np.uint8)  # grey table
    for r0, r1, c0, c1, z in boxes:
        depth[r0:r1, c0:c1] = z
        colour[r0:r1, c0:c1] = rgb_box
    return head + depth.tobytes() + (colour.tobytes() if flags & 2 else b"")


def find_grasp_seeds():
    box = [(10, 22, 8, 24, 100)]
    two = [(4, 16, 4, 20, 100), (20, 30, 22, 40, 90)]
    holes = [(10, 22, 8, 24, 100), (0, 3, 0, 3, 0), (14, 15, 14, 15, 255)]
    return {
        "box_f32": frame(32, 32, 0, boxes=box),
        "box_f64_rgb_camera": frame(32, 32, 1 | 2 | 4, boxes=box),
        "box_fortran_padded_reversed": frame(32, 32, 8 | 16 | 32, boxes=box),
        "two_boxes_planar_rgb": frame(36, 48, 2 | 64, boxes=two, rgb_box=0),
        "holes_camera_foreground": frame(32, 32, 4, object_test=2, boxes=holes),
        "tiny_1x1": frame(1, 1, 0),
        "bad_n_best": frame(8, 8, 0, n_best=0),
        "raw_f32": bytes([15, 15, 128 | 4, 8, 0, 150, 5, 0x88] + [0] * 8)
        + np.linspace(0.5, 1.0, 256, dtype="<f4").tobytes(),
    }


def npy(array, version=None):
    out = io.BytesIO()
    if version is None:
        np.save(out, array)
    else:
        np.lib.format.write_array(out, array, version=version)
    return out.getvalue()


def npy_seeds():
    ramp = np.linspace(0.5, 1.0, 48, dtype=np.float32).reshape(6, 8)
    return {
        "f4_c": npy(ramp),
        "f8_fortran": npy(np.asfortranarray(ramp.astype(np.float64))),
        "u2_mm": npy((ramp * 1000).astype(np.uint16)),
        "f4_v2": npy(ramp, version=(2, 0)),
        "f4_bigendian": npy(ramp.astype(">f4")),
        "f4_3d": npy(ramp.reshape(2, 3, 8)),
        "truncated": npy(ramp)[:-7],
        "bomb_30000x30000_truncated": npy_header((30000, 30000)) + bytes(64),
        "bomb_32767x32767_u2": npy_header((32767, 32767), "<u2"),
        "rgb_u1_truncated": npy(np.zeros((6, 8, 3), np.uint8))[:-5],
    }


def npy_header(shape, descr="<f4"):
    """A .npy header declaring `shape` with no data after it: a bomb if the reader trusted it."""
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, {"descr": descr, "fortran_order": False, "shape": shape})
    return out.getvalue()


def hostile_module():
    """bench/hostile_files.py (bench/ is no package)."""
    spec = importlib.util.spec_from_file_location("hostile_files", HERE.parents[1] / "bench" / "hostile_files.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def hostile_files(max_bytes=16384):
    """Its files (bombs, truncated files, corrupt headers) that fit the fuzzers' -max_len: {name: bytes}."""
    return {name: data for name, (data, _) in hostile_module().hostile_files().items() if len(data) <= max_bytes}


def image_header_seeds():
    """The hostile PNG, JPEG, TIFF and .npy files, and small valid ones inside the target's
    64 x 64 budget, so that the readers decode them too."""
    h = hostile_module()
    ramp = (np.arange(48, dtype=np.uint16) + 600).reshape(6, 8)
    png16 = b"".join(b"\0" + row.astype(">u2").tobytes() for row in ramp)
    rgb8 = b"".join(b"\0" + bytes([200, 100, 20] * 8) for _ in range(6))
    seeds = {name.replace(".", "_"): data for name, data in hostile_files().items()}
    seeds["valid_u2_6x8_npy"] = npy(ramp)
    seeds["valid_16bit_6x8_png"] = h.png_declaring(
        8, 6, h.png_chunk(b"IDAT", zlib.compress(png16)) + h.png_chunk(b"IEND", b"")
    )
    seeds["valid_rgb_6x8_png"] = h.png_declaring(
        8, 6, h.png_chunk(b"IDAT", zlib.compress(rgb8)) + h.png_chunk(b"IEND", b""), bit_depth=8, colour_type=2
    )
    seeds["valid_float_6x8_tiff"] = h.tiff_declaring(8, 6, extra=(ramp / 1000.0).astype("<f4").tobytes())
    return seeds


def npy_hostile_seeds():
    """The hostile .npy files (bombs, truncated, corrupt dicts) for fuzz_npy."""
    return {"hostile_" + name[: -len(".npy")]: data for name, data in hostile_files().items() if name.endswith(".npy")}


def json_seeds():
    return {
        "camera": json.dumps({"fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5}),
        "camera_missing_cy": json.dumps({"fx": 600.0, "fy": 600.0, "cx": 319.5}),
        "camera_bad_fx": json.dumps({"fx": -1, "fy": "600", "cx": 0, "cy": 0}),
        "config": json.dumps(
            {
                "edge_threshold": 0.02,
                "max_opening_px": 80,
                "grasps_per_object": 3,
                "object_test": "foreground",
                "object_hues": [[350, 10], [20, 40]],
            }
        ),
        "config_unknown_key": json.dumps({"edge_treshold": 0.02}),
        "config_bad_types": json.dumps({"min_object_area_px": 2.5, "object_hues": [[1, 2, 3]], "range_weight": None}),
        "not_an_object": "[1, 2, 3]",
    }


def main():
    targets = {
        "fuzz_find_grasp": find_grasp_seeds(),
        "fuzz_npy": {**npy_seeds(), **npy_hostile_seeds()},
        "fuzz_json": json_seeds(),
        "fuzz_image_header": image_header_seeds(),
    }
    for target, seeds in targets.items():
        folder = HERE / "corpus" / target
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in seeds.items():
            (folder / name).write_bytes(data.encode() if isinstance(data, str) else data)


if __name__ == "__main__":
    main()
