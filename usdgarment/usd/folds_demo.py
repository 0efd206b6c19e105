"""Writing the buckling-mesh demo cylinders (paper Fig. 6, Fig. 9) as USD layers.

Each layer is in cm (metersPerUnit 0.01), Y up, with defaultPrim ``/FoldsDemo`` (Xform,
kind component) holding one UsdGeomMesh per named mesh; a mesh given as a (T, n, 3) stack
gets time-sampled points (time codes 0 .. T - 1, e.g. progressive bending) and the
stage's start and end time codes. Standard schemas only.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, Vt

__all__ = ["folds_demo", "write_folds_demo"]


def _extent(V: np.ndarray) -> Vt.Vec3fArray:
    lo, hi = V.min(axis=0), V.max(axis=0)
    return Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])


def write_folds_demo(
    path: str | Path,
    meshes: Sequence[tuple[str, ArrayLike, ArrayLike]],
    *,
    colors: Sequence[tuple[float, float, float]] | None = None,
) -> Path:
    """Write named triangle meshes (cm) to a USD layer under ``/FoldsDemo``.

    Parameters
    ----------
    path : output ``.usda`` / ``.usdc`` file.
    meshes : sequence of ``(name, V, F)``: name a valid prim name; V (n,3) float cm, or
        (T, n, 3) for time-sampled points at time codes 0 .. T - 1; F (m,3) int triangles.
    colors : optional RGB in [0, 1] per mesh (``primvars:displayColor``).

    Returns
    -------
    The path written.

    Raises
    ------
    ValueError naming the mesh for bad shapes, indices or names.

    Example
    -------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from pxr import Usd
    >>> folder = tempfile.TemporaryDirectory()
    >>> V, F = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])
    >>> path = write_folds_demo(os.path.join(folder.name, "demo.usda"), [("tri", V, F)])
    >>> stage = Usd.Stage.Open(str(path))
    >>> [str(p.GetPath()) for p in stage.Traverse()]
    ['/FoldsDemo', '/FoldsDemo/tri']
    >>> folder.cleanup()
    """
    path = Path(path)
    stage = Usd.Stage.CreateInMemory(path.name)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    root = UsdGeom.Xform.Define(stage, "/FoldsDemo")
    Usd.ModelAPI(root.GetPrim()).SetKind(Kind.Tokens.component)
    stage.SetDefaultPrim(root.GetPrim())
    n_times = 0
    for k, (name, V, F) in enumerate(meshes):
        V = np.asarray(V, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        if not (isinstance(name, str) and Sdf.Path.IsValidIdentifier(name)):
            raise ValueError(f"mesh name {name!r} is not a valid prim name")
        if V.ndim == 2:
            V = V[None]
        if V.ndim != 3 or V.shape[2] != 3 or not np.all(np.isfinite(V)):
            raise ValueError(f"mesh {name!r}: V must be finite (n,3) or (T,n,3), got {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3 or F.size == 0 or F.min() < 0 or F.max() >= V.shape[1]:
            raise ValueError(f"mesh {name!r}: F must be (m,3) indices into V")
        mesh = UsdGeom.Mesh.Define(stage, f"/FoldsDemo/{name}")
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(F), 3, np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(F.astype(np.int32).ravel()))
        points, extent = mesh.CreatePointsAttr(), mesh.CreateExtentAttr()
        if len(V) == 1:
            points.Set(Vt.Vec3fArray.FromNumpy(V[0].astype(np.float32)))
            extent.Set(_extent(V[0]))
        else:
            n_times = max(n_times, len(V))
            for t, Vt_ in enumerate(V):
                points.Set(Vt.Vec3fArray.FromNumpy(Vt_.astype(np.float32)), float(t))
                extent.Set(_extent(Vt_), float(t))
        if colors is not None:
            mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.constant).Set(
                Vt.Vec3fArray([Gf.Vec3f(*map(float, colors[k]))])
            )
    if n_times:
        stage.SetStartTimeCode(0.0)
        stage.SetEndTimeCode(float(n_times - 1))
        stage.SetTimeCodesPerSecond(24.0)
    path.parent.mkdir(parents=True, exist_ok=True)
    stage.GetRootLayer().Export(str(path))
    return path


def folds_demo(outdir: str | Path) -> list[Path]:
    """Write the demo cylinders of Fig. 6 and Fig. 9 (``usdgarment.folds.demo``) as USD
    layers and PNGs into ``outdir`` (created if missing).

    Returns the paths written (``.usda`` and ``.png``, in pairs), in the order of the demos.
    """
    from usdgarment.folds.demo import COLOUR, demo_meshes
    from usdgarment.preview import render, save_png

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, points, faces, (meshes, view, size) in demo_meshes():
        written.append(
            write_folds_demo(outdir / f"{name}.usda", [(name, points, faces)], colors=[COLOUR])
        )
        png = outdir / f"{name}.png"
        save_png(png, render(meshes, view=view, size=size))
        written.append(png)
    return written
