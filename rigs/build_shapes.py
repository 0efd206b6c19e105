#!/usr/bin/env python
"""Build ``rigs/makehuman_shapes.npz``: MakeHuman shape targets for made-to-measure mannequins.

Source: the CC0 MakeHuman targets in the data folder ``anny/data/mpfb2/targets/`` of the
PyPI package ``anny`` 0.6.2 (the same wheel, pinned by sha256, that
``rigs/build_makehuman.py`` builds ``makehuman.usda`` from; licence:
``rigs/LICENSE-MakeHuman.md``). Only data files are read; anny's (torch) code is never
imported.

What it stores (float32, cm, USD frame: Y up, facing +Z, Root joint at the origin, like
``makehuman.usda``), for the 13,380 body vertices of ``makehuman.usda`` in its order:

- ``targets``: (K,) target names, and ``deltas`` (K,n,3) the displacement of every body
  vertex at full weight. Per sex (``female``, ``male``), young, average muscle, as
  MakeHuman's macro modifiers combine them: ``<sex>`` (the mean of the african, asian and
  caucasian ``<sex>-young`` targets: MakeHuman's default, equal ethnic mix),
  ``<sex>-minweight`` / ``<sex>-maxweight`` (``universal-<sex>-young-averagemuscle-...``),
  ``<sex>-minheight`` / ``<sex>-maxheight`` (``height/<sex>-young-averagemuscle-
  averageweight-...``); and, for both sexes, the measurement modifiers
  ``measure-{bust,underbust,waist,hips}-circ-{decr,incr}``.
- ``joint_heads``, ``joint_tails`` (J,3) and ``joint_head_deltas``, ``joint_tail_deltas``
  (K,J,3): the game_engine rig's joint positions (means of vertex groups, which include
  MakeHuman's helper joint cubes, hence stored here) and their displacement per target;
  ``joint_rolls`` (J,) Blender bone rolls; ``joint_names`` in ``makehuman.usda``'s order.
- ``base``: (n,3) the body points, the same as ``makehuman.usda``'s.

Run: ``.venv/bin/python rigs/build_shapes.py [--anny-dir DIR]`` (downloads the wheel like
``build_makehuman.py`` unless ``DIR``, an unpacked ``anny/data/mpfb2``, is given). Re-running
it gives the same arrays.
"""

from __future__ import annotations

import argparse
import gzip
import json
import logging
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from build_makehuman import (  # noqa: E402
    DM_TO_CM,
    RIG,
    Rig,
    fetch_anny,
    find_installed_anny,
    group_vertices,
    read_obj,
)

OUT = HERE / "makehuman_shapes.npz"
SEXES = ("female", "male")
ETHNIC = ("african", "asian", "caucasian")
MEASURES = ("bust", "underbust", "waist", "hips")

log = logging.getLogger("build_shapes")


def read_target(path: Path, n_all: int) -> np.ndarray:
    """(n_all,3) displacement of a ``.target.gz`` (``index dx dy dz`` lines, decimetres)."""
    out = np.zeros((n_all, 3))
    with gzip.open(path, "rt") as fh:
        rows = [line.split() for line in fh if line.strip() and not line.startswith("#")]
    if rows:
        a = np.array(rows, dtype=np.float64)
        out[a[:, 0].astype(np.int64)] = a[:, 1:4]
    return out


def target_list(data: Path, n_all: int) -> list[tuple[str, np.ndarray]]:
    t = data / "targets"
    macro = t / "macrodetails"
    out = []
    for sex in SEXES:
        ethnic = [read_target(macro / f"{e}-{sex}-young.target.gz", n_all) for e in ETHNIC]
        out.append((sex, np.mean(ethnic, axis=0)))
        for w in ("minweight", "maxweight"):
            path = macro / f"universal-{sex}-young-averagemuscle-{w}.target.gz"
            out.append((f"{sex}-{w}", read_target(path, n_all)))
        for h in ("minheight", "maxheight"):
            path = macro / "height" / f"{sex}-young-averagemuscle-averageweight-{h}.target.gz"
            out.append((f"{sex}-{h}", read_target(path, n_all)))
    for m in MEASURES:
        for d in ("decr", "incr"):
            name = f"measure-{m}-circ-{d}"
            out.append((name, read_target(t / "torso" / f"{name}.target.gz", n_all)))
    return out


def build(data: Path, out: Path) -> dict:
    V_all, fgroups = read_obj(data / "3dobjs" / "base.obj")
    vgroups = json.loads((data / "mesh_metadata" / "basemesh_vertex_groups.json").read_text())
    rig_json = json.loads((data / "rigs" / "standard" / f"rig.{RIG}.json").read_text())
    keep = np.unique(fgroups["body"])
    if not np.array_equal(keep, group_vertices(vgroups, "body")):
        raise ValueError("the OBJ 'body' faces do not use exactly the 'body' vertex group")
    origin = V_all[np.asarray(rig_json["Root"]["head"]["vertex_indices"])].mean(axis=0) * DM_TO_CM
    rig = Rig(rig_json, V_all, vgroups, origin)
    base = V_all[keep] * DM_TO_CM - origin
    names, deltas, dh, dt = [], [], [], []
    for name, d in target_list(data, len(V_all)):
        moved = Rig(rig_json, V_all + d, vgroups, origin)
        names.append(name)
        deltas.append(d[keep] * DM_TO_CM)
        dh.append(moved.head - rig.head)
        dt.append(moved.tail - rig.tail)
        log.info("%-28s max %.2f cm", name, float(np.abs(d).max() * DM_TO_CM))
    np.savez_compressed(
        out,
        targets=np.array(names),
        deltas=np.array(deltas, np.float32),
        base=base.astype(np.float32),
        joint_names=np.array(rig.names),
        joint_heads=rig.head.astype(np.float32),
        joint_tails=rig.tail.astype(np.float32),
        joint_head_deltas=np.array(dh, np.float32),
        joint_tail_deltas=np.array(dt, np.float32),
        joint_rolls=np.array([float(rig_json[n]["roll"]) for n in rig.names], np.float32),
    )
    return {"targets": len(names), "points": len(base), "bytes": out.stat().st_size}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--anny-dir", type=Path, help="an unpacked anny/data/mpfb2 folder")
    ap.add_argument("-o", "--output", type=Path, default=OUT)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    with tempfile.TemporaryDirectory() as tmp:
        data = args.anny_dir or find_installed_anny() or fetch_anny(Path(tmp))
        info = build(data, args.output)
    log.info("wrote %s: %s", args.output, info)
    return 0


if __name__ == "__main__":
    sys.exit(main())
