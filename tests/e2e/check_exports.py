#!/usr/bin/python3
"""Opens a bundle's standard exports the way their users' tools do, and reports what they saw.

    check_exports.py BUNDLE OUT_DIR

Prints one JSON object (format "strata.e2e_exports", version 1) on stdout; e2e_test.cc compares
it with what Strata's own readers give. Written for Debian's python3 with python3-open3d (which
brings numpy) and python3-yaml; no Strata code is used here, so the checks are independent.

- grid.yaml/costmap.yaml: nav2 map_server's loader (nav2_map_server/src/map_io.cpp) reproduced:
  required keys image, resolution, origin (exactly three values), free_thresh, occupied_thresh,
  negate (int or bool); mode optional (trinary, scale or raw; default trinary); the image path
  relative to the YAML's folder. Each pixel: shade = value / 255, occ = shade if negate else
  1 - shade; trinary: occ > occupied_thresh -> 100, occ < free_thresh -> 0, else -1; scale:
  the same ends with rint((occ - free) / (occupied - free) * 100) between; raw:
  round(shade * 255) if it lies in 0..100, else -1. Image row 0 is the highest map row. The
  decoded cells are written to OUT_DIR/<stem>.nav2 (int8, row 0 = lowest y).
- trajectory.tum: evo's read_tum_trajectory_file (lines starting with '#' skipped, fields split on
  single spaces, exactly 8 per row, all floats) and the TUM benchmark's associate.py
  read_file_list (',' and tabs as spaces, empty fields dropped, stamps as dictionary keys).
- cloud.pcd: open3d.io.read_point_cloud.
"""
import csv
import json
import math
import os
import sys


def fail(what):
    raise SystemExit(f"check_exports: {what}")


def read_pgm(path):
    data = open(path, 'rb').read()
    pos = 0
    fields = []
    # Header: magic, width, height, maxval, separated by whitespace; '#' comments to end of line.
    while len(fields) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b'#':
            while pos < len(data) and data[pos] not in (10, 13):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        fields.append(data[start:pos].decode('ascii'))
    pos += 1  # the single whitespace byte before the raster
    if fields[0] != 'P5':
        fail(f'{path}: magic {fields[0]!r}, expected P5')
    width, height, maxval = int(fields[1]), int(fields[2]), int(fields[3])
    if maxval != 255:
        fail(f'{path}: maxval {maxval}')
    raster = data[pos:]
    if len(raster) != width * height:
        fail(f'{path}: {len(raster)} pixel bytes for {width}x{height}')
    return width, height, raster


def nav2_load(yaml_path, out_dir):
    import yaml
    doc = yaml.safe_load(open(yaml_path))
    for key in ('image', 'resolution', 'origin', 'free_thresh', 'occupied_thresh', 'negate'):
        if key not in doc:
            fail(f'{yaml_path}: no {key!r} (map_server requires it)')
    image = str(doc['image'])
    if not image:
        fail(f'{yaml_path}: empty image tag')
    if not image.startswith('/'):
        image = os.path.join(os.path.dirname(yaml_path), image)
    origin = [float(v) for v in doc['origin']]
    if len(origin) != 3:
        fail(f"{yaml_path}: origin has {len(origin)} elements, map_server needs 3")
    negate = doc['negate']
    if not isinstance(negate, (int, bool)):
        fail(f'{yaml_path}: negate {negate!r} is neither int nor bool')
    mode = doc.get('mode', 'trinary')
    if mode not in ('trinary', 'scale', 'raw'):
        fail(f'{yaml_path}: mode {mode!r}')
    free, occupied = float(doc['free_thresh']), float(doc['occupied_thresh'])
    resolution = float(doc['resolution'])
    width, height, raster = read_pgm(image)
    lut = []
    for v in range(256):
        shade = v / 255.0
        occ = shade if negate else 1.0 - shade
        if mode == 'trinary':
            cell = 100 if occupied < occ else (0 if occ < free else -1)
        elif mode == 'scale':  # a PGM has no alpha: every pixel is opaque
            cell = 100 if occupied < occ else (
                0 if occ < free else int(round((occ - free) / (occupied - free) * 100.0)))
        else:
            p = round(shade * 255)
            cell = p if 0 <= p <= 100 else -1
        lut.append(cell)
    import numpy as np
    image = np.frombuffer(raster, dtype=np.uint8).reshape(height, width)
    table = np.array(lut, dtype=np.int8)
    cells = table[image[::-1, :]]  # image row 0 is the highest map row (map_io.cpp)
    histogram = np.bincount(image.ravel(), minlength=256)
    pixels, counts = {}, {}
    for v in range(256):
        if histogram[v]:
            pixels[str(v)] = int(histogram[v])
            counts[str(lut[v])] = counts.get(str(lut[v]), 0) + int(histogram[v])
    stem = os.path.splitext(os.path.basename(yaml_path))[0]
    with open(os.path.join(out_dir, stem + '.nav2'), 'wb') as f:
        f.write(cells.tobytes())
    return {'width': width, 'height': height, 'resolution': resolution, 'origin': origin,
            'mode': mode, 'negate': int(negate), 'free_thresh': free,
            'occupied_thresh': occupied, 'pixel_values': pixels, 'cell_values': counts,
            'cells_file': stem + '.nav2'}


def evo_tum(path):
    with open(path) as f:
        rows = list(csv.reader((line for line in f if not line.startswith('#')), delimiter=' '))
    if rows and len(rows[0]) != 8:
        fail(f'{path}: evo needs 8 entries per row, no trailing space (row 1 has {len(rows[0])})')
    try:
        mat = [[float(v) for v in row] for row in rows]
    except ValueError as e:
        fail(f'{path}: evo cannot convert a field to float: {e}')
    if any(len(r) != 8 for r in mat):
        fail(f'{path}: evo needs 8 entries on every row')
    stamps = [r[0] for r in mat]
    increasing = all(b > a for a, b in zip(stamps, stamps[1:]))
    norm_error = max((abs(math.sqrt(sum(q * q for q in r[4:8])) - 1.0) for r in mat), default=0)
    finite = all(math.isfinite(v) for r in mat for v in r)
    return {'poses': len(mat), 'strictly_increasing': increasing, 'finite': finite,
            'max_quaternion_norm_error': norm_error,
            'first': mat[0] if mat else None, 'last': mat[-1] if mat else None}


def tum_associate(path):
    text = open(path).read().replace(',', ' ').replace('\t', ' ')
    rows = [[v.strip() for v in line.split(' ') if v.strip() != '']
            for line in text.split('\n') if len(line) > 0 and line[0] != '#']
    entries = dict((float(r[0]), r[1:]) for r in rows if len(r) > 1)
    return {'stamps': len(entries), 'fields_per_row': sorted({len(v) for v in entries.values()})}


def open3d_pcd(path):
    import numpy as np
    import open3d as o3d
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    pc = o3d.io.read_point_cloud(path, format='pcd')
    pts = np.asarray(pc.points)
    out = {'points': int(pts.shape[0]), 'has_colors': bool(pc.has_colors())}
    if pts.shape[0]:
        out['min'] = pts.min(axis=0).tolist()
        out['max'] = pts.max(axis=0).tolist()
        out['mean'] = pts.mean(axis=0).tolist()
    if pc.has_colors():
        out['mean_rgb'] = (np.asarray(pc.colors).mean(axis=0) * 255.0).tolist()
    return out


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    bundle, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    report = {'format': 'strata.e2e_exports', 'version': 1}
    for stem in ('grid', 'costmap'):
        yaml_path = os.path.join(bundle, stem + '.yaml')
        if os.path.exists(yaml_path):
            report[stem] = nav2_load(yaml_path, out_dir)
    tum = os.path.join(bundle, 'trajectory.tum')
    if os.path.exists(tum):
        report['trajectory_evo'] = evo_tum(tum)
        report['trajectory_associate'] = tum_associate(tum)
    pcd = os.path.join(bundle, 'cloud.pcd')
    if os.path.exists(pcd):
        report['cloud_open3d'] = open3d_pcd(pcd)
    print(json.dumps(report))


if __name__ == '__main__':
    main()
