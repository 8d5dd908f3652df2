#!/usr/bin/env python3
"""Writes the bad-input corpus of tests/bad_inputs/ (run from anywhere; the files are committed).

Every file is small and hand-shaped to break exactly one rule; cases.txt says how each is run and
what the error must say. Fuzzer-found inputs (fuzz_*) are not written here: they are kept as
found.
"""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))

FIELDS6 = "x y z normal_x normal_y normal_z"
# Inward normals of 8 points of a small box-ish object (metres).
GOOD = [
    (0.00, 0.00, 0.00, 0.577, 0.577, 0.577),
    (0.05, 0.00, 0.00, -0.577, 0.577, 0.577),
    (0.00, 0.05, 0.00, 0.577, -0.577, 0.577),
    (0.00, 0.00, 0.05, 0.577, 0.577, -0.577),
    (0.05, 0.05, 0.00, -0.577, -0.577, 0.577),
    (0.05, 0.00, 0.05, -0.577, 0.577, -0.577),
]


def header(points, data, fields=FIELDS6, size=None, type_=None, count=None, width=None,
           extra=""):
    n = len(fields.split())
    size = size or " ".join(["4"] * n)
    type_ = type_ or " ".join(["F"] * n)
    count = count or " ".join(["1"] * n)
    width = points if width is None else width
    return (f"# .PCD v0.7 - fcgrasp bad-input corpus\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\n"
            f"TYPE {type_}\nCOUNT {count}\nWIDTH {width}\nHEIGHT 1\n"
            f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\n{extra}DATA {data}\n")


def ascii_rows(rows):
    return "".join(" ".join(str(v) for v in r) + "\n" for r in rows)


def binary_rows(rows):
    return b"".join(struct.pack("<6f", *r) for r in rows)


def write(name, content):
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(content)


def png(width, height, bit_depth, colour_type, pixel_bytes):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    raw = b"".join(b"\0" + pixel_bytes[r * len(pixel_bytes) // height:
                                         (r + 1) * len(pixel_bytes) // height]
                   for r in range(height))
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) +
            chunk(b"IEND", b""))


def main():
    # --- PCD, read by `fcgrasp grasp` (strict) ---
    write("pcd_truncated_binary.pcd",
          header(6, "binary").encode() + binary_rows(GOOD)[:-10])
    write("pcd_points_larger_ascii.pcd", header(8, "ascii") + ascii_rows(GOOD))
    write("pcd_points_smaller_ascii.pcd", header(5, "ascii") + ascii_rows(GOOD))
    write("pcd_points_smaller_binary.pcd", header(5, "binary").encode() + binary_rows(GOOD))
    write("pcd_unknown_type.pcd", header(6, "ascii", type_="F F F X F F") + ascii_rows(GOOD))
    write("pcd_float16_type.pcd", header(6, "ascii", size="4 4 4 2 4 4") + ascii_rows(GOOD))
    write("pcd_missing_data.pcd",
          header(6, "ascii").replace("DATA ascii\n", "") + ascii_rows(GOOD))
    body = binary_rows(GOOD)
    write("pcd_compressed_corrupt_size.pcd",
          header(6, "binary_compressed").encode() + struct.pack("<II", 5000, len(body)) + body)
    write("pcd_compressed_wrong_uncompressed.pcd",
          header(6, "binary_compressed").encode() + struct.pack("<II", len(body), 999) + body)
    rows = list(GOOD)
    rows[2] = ("nan", 0.05, 0.0, 0.577, -0.577, 0.577)
    write("pcd_nan_coordinate.pcd", header(6, "ascii") + ascii_rows(rows))
    rows = list(GOOD)
    rows[1] = (0.05, 0.0, 0.0, "inf", 0.577, 0.577)
    write("pcd_inf_normal.pcd", header(6, "ascii") + ascii_rows(rows))
    rows = list(GOOD)
    rows[3] = (0.0, 0.0, 0.05, 0, 0, 0)
    write("pcd_zero_normal.pcd", header(6, "ascii") + ascii_rows(rows))
    same = [(0.01, 0.02, 0.03) + r[3:] for r in GOOD]
    write("pcd_identical_points.pcd", header(6, "ascii") + ascii_rows(same))
    write("pcd_three_points.pcd", header(3, "ascii") + ascii_rows(GOOD[:3]))
    filler = ascii_rows(GOOD * 4)
    write("pcd_ten_million_ascii.pcd", header(10000000, "ascii") + filler[:1024 - 250])
    write("pcd_ten_million_binary.pcd",
          header(10000000, "binary").encode() + binary_rows(GOOD * 4)[:700])
    rows = list(GOOD)
    rows[4] = (1e30, 0.05, 0.0, -0.577, -0.577, 0.577)
    write("pcd_huge_coordinate.pcd", header(6, "ascii") + ascii_rows(rows))
    rows = list(GOOD)
    rows[1] = (0.05, "abc", 0.0, -0.577, 0.577, 0.577)
    write("pcd_not_a_number.pcd", header(6, "ascii") + ascii_rows(rows))
    rows = [r[:5] if i == 3 else r for i, r in enumerate(GOOD)]
    write("pcd_wrong_value_count.pcd", header(6, "ascii") + ascii_rows(rows))
    write("pcd_no_normals.pcd", header(6, "ascii", fields="x y z") +
          ascii_rows(r[:3] for r in GOOD))
    write("pcd_width_mismatch.pcd", header(6, "ascii", width=5) + ascii_rows(GOOD))
    write("pcd_second_points_line.pcd",
          header(6, "ascii", extra="POINTS 100000\n") + ascii_rows(GOOD))
    write("pcd_unknown_entry.pcd", header(6, "ascii", extra="COLOUR red\n") + ascii_rows(GOOD))
    # --- PCD and PLY through the scan loader of `fcgrasp run` ---
    write("scan_ten_million.yaml",
          "# The 1 kB file claiming 10 million points, through the pipeline's scan loader.\n"
          "source: {type: pcd, path: pcd_ten_million_binary.pcd}\n")
    write("scan_compressed_corrupt_size.yaml",
          "source: {type: pcd, path: pcd_compressed_corrupt_size.pcd}\n")
    write("scan_truncated.ply",
          "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
          "property float y\nproperty float z\nend_header\n".encode() + struct.pack("<9f", *[0.1] * 9))
    write("scan_truncated_ply.yaml", "source: {type: ply, path: scan_truncated.ply}\n")
    # --- depth images and intrinsics ---
    write("depth_gray8.png", png(4, 3, 8, 0, bytes(range(12))))
    write("depth_rgb8.png", png(4, 3, 8, 2, bytes(range(36))))
    write("depth_zero.png", png(4, 3, 16, 0, bytes(24)))
    huge = png(4, 3, 16, 0, bytes(24))
    huge = huge[:16] + struct.pack(">II", 100000, 100000) + huge[24:]
    write("depth_huge_header.png", huge)
    write("depth_truncated.png", b"\x89PNG\r\n\x1a\n\0\0\0\x0dIH")
    intr = "{fx: 525, fy: 525, cx: 1.5, cy: 1}"
    write("depth_gray8.yaml", f"source: {{type: depth, depth: depth_gray8.png, intrinsics: {intr}}}\n")
    write("depth_rgb8.yaml", f"source: {{type: depth, depth: depth_rgb8.png, intrinsics: {intr}}}\n")
    write("depth_huge_header.yaml",
          f"source: {{type: depth, depth: depth_huge_header.png, intrinsics: {intr}}}\n")
    write("depth_truncated.yaml",
          f"source: {{type: depth, depth: depth_truncated.png, intrinsics: {intr}}}\n")
    write("depth_missing_intrinsics.yaml", "source:\n  type: depth\n  depth: depth_zero.png\n")
    write("depth_missing_intrinsics_file.yaml",
          "source: {type: depth, depth: depth_zero.png, intrinsics: no_such_camera.yaml}\n")
    write("intrinsics_fx_zero.yaml", "fx: 0\nfy: 525\ncx: 1.5\ncy: 1\n")
    write("depth_fx_zero_file.yaml",
          "source: {type: depth, depth: depth_zero.png, intrinsics: intrinsics_fx_zero.yaml}\n")
    write("depth_fx_zero_inline.yaml",
          "source:\n  type: depth\n  depth: depth_zero.png\n"
          "  intrinsics: {fx: 0, fy: 525, cx: 1.5, cy: 1}\n")
    # --- meshes ---
    write("mesh_face_past_vertices.ply",
          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
          "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
          "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    write("mesh_face_past_vertices.yaml", "source: {type: mesh, path: mesh_face_past_vertices.ply}\n")
    write("mesh_face_past_vertices.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    write("mesh_face_past_vertices_obj.yaml",
          "source: {type: mesh, path: mesh_face_past_vertices.obj}\n")
    # --- pipeline configs ---
    torus = "source: {type: torus, count: 200}\n"
    write("yaml_unknown_stage.yaml", torus + "stages:\n  - voxel: {leaf_size: 0.01}\n")
    write("yaml_unknown_key.yaml", torus + "stages:\n  - voxel_downsample: {leafsize: 0.01}\n")
    write("yaml_wrong_type.yaml", torus + "stages:\n  - voxel_downsample: {leaf_size: abc}\n")
    write("yaml_negative_leaf_size.yaml",
          torus + "stages:\n  - voxel_downsample: {leaf_size: -0.01}\n")
    write("yaml_half_angle_0.yaml", torus + "grasp:\n  half_angle_deg: 0\n")
    write("yaml_half_angle_90.yaml", torus + "grasp:\n  half_angle_deg: 90\n")
    write("yaml_depth_0.yaml", torus + "grasp:\n  depth: 0\n")
    write("yaml_subdivision_1.yaml", torus + "grasp:\n  subdivision: 1\n")
    write("yaml_empty_stages_no_normals.yaml",
          "# x y z only and no stage to estimate normals: the search cannot run.\n"
          "source: {type: pcd, path: pcd_no_normals.pcd}\nstages: []\n")
    write("yaml_syntax_error.yaml", torus + "stages: [ {voxel_downsample: {leaf_size: 0.01}\n")
    write("yaml_unknown_top_level.yaml", torus + "colour: red\n")
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    for i, name in enumerate("bcdefgh"):
        prev = "abcdefgh"[i]
        bomb += f"{name}: &{name} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
    write("yaml_alias_bomb.yaml", torus + "x_bomb:\n" +
          "".join("  " + line + "\n" for line in bomb.splitlines()))
    write("yaml_map_as_key.yaml", torus + "stages:\n  - ? [a, b]\n    : {}\n")
    # Values of the wrong YAML kind: each names its full key and line.
    pose = "[0, 0, 0, 0, 0, 0, 1]"
    depth_src = "source:\n  type: depth\n"
    write("yaml_depth_as_list.yaml",
          depth_src + f"  depth: [depth_zero.png]\n  intrinsics: {intr}\n")
    write("yaml_frames_not_a_list.yaml",
          depth_src + f"  frames: depth_zero.png\n  intrinsics: {intr}\n")
    write("yaml_frame_depth_as_map.yaml",
          depth_src + f"  intrinsics: {intr}\n  frames:\n"
          f"    - {{depth: depth_zero.png, pose: {pose}}}\n"
          f"    - {{depth: depth_zero.png, pose: {pose}}}\n"
          f"    - {{depth: {{file: depth_zero.png}}, pose: {pose}}}\n")
    write("yaml_mask_as_number_list.yaml",
          depth_src + f"  depth: depth_zero.png\n  mask: [1, 2]\n  intrinsics: {intr}\n")
    write("yaml_intrinsics_as_list.yaml",
          depth_src + "  depth: depth_zero.png\n  intrinsics: [525, 525, 1.5, 1]\n")
    write("yaml_source_type_as_map.yaml", "source:\n  type: {name: torus}\n  count: 200\n")
    write("yaml_source_key_as_map.yaml", "source:\n  type: torus\n  ? {count: 1}\n  : 200\n")
    write("yaml_scan_path_as_list.yaml",
          "source:\n  type: pcd\n  scans:\n    - {path: [pcd_three_points.pcd]}\n")
    write("yaml_units_as_list.yaml", "source:\n  type: torus\n  units: [mm]\n")
    write("yaml_stage_params_as_list.yaml", torus + "stages:\n  - voxel_downsample: [0.01]\n")
    write("yaml_grasp_depth_string.yaml", torus + "grasp:\n  depth: four\n")
    write("yaml_output_as_list.yaml", torus + "output: [out]\n")
    # --- grasps files for `fcgrasp verify` ---
    write("verify_bad_torque_reference.json",
          '{"format": "fcgrasp.grasps/1", "parameters": {"half_angle_deg": 10},'
          ' "torque_reference": {"center": "origin", "length": 1}, "grasps": []}\n')
    write("verify_not_json.json", '{"format": "fcgrasp.grasps/1", "grasps": [\n')
    # --- valid but degenerate (tests/apps/test_degenerate_inputs.cpp) ---
    plane = [(0.01 * (i % 5), 0.01 * (i // 5), 0.0, 0.0, 0.0, -1.0 if i % 2 else 1.0)
             for i in range(25)]
    write("degenerate_plane.pcd", header(25, "ascii") + ascii_rows(plane))
    line = [(0.01 * i, 0.0, 0.0, 0.0, (1 if i % 2 else -1) * 0.6, 0.8) for i in range(20)]
    write("degenerate_line.pcd", header(20, "ascii") + ascii_rows(line))
    write("degenerate_zero_depth.yaml",
          "# Every pixel 0 (no return): 12 holes, no point.\n"
          f"source: {{type: depth, depth: depth_zero.png, intrinsics: {intr}}}\n"
          "stages:\n  - estimate_normals: {k: 8}\n  - orient_normals: {method: viewpoint}\n")
    write("degenerate_zero_area.obj",
          "v 0 0 0\nv 0.01 0 0\nv 0.02 0 0\nv 0 0 0.01\nf 1 2 3\nf 1 1 4\nf 4 4 4\n")
    write("degenerate_zero_area.yaml", "source: {type: mesh, path: degenerate_zero_area.obj}\n")
    # A spherical cap seen from one side (inward normals within 60 deg of -z) with NaN points.
    cap = []
    for i in range(40):
        u = (i + 0.5) / 40.0
        phi = 2.399963 * i
        z = 0.5 + 0.5 * u
        r = math.sqrt(1 - z * z)
        p = (r * math.cos(phi), r * math.sin(phi), z)
        cap.append(tuple(round(0.05 * c, 6) for c in p) + tuple(round(-c, 6) for c in p))
    cap[5] = ("nan", "nan", "nan") + cap[5][3:]
    cap[17] = cap[17][:3] + ("nan", 0, 0)
    cap[30] = (0.01, "inf", 0.02) + cap[30][3:]
    write("degenerate_nan_points.pcd", header(40, "ascii") + ascii_rows(cap))
    write("degenerate_nan_points.yaml",
          "source: {type: pcd, path: degenerate_nan_points.pcd, normals: inward}\n"
          "grasp: {depth: 2}\n")


if __name__ == "__main__":
    main()
