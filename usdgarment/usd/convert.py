"""Conversion between a stage's units and up axis and usdgarment's (cm, Y up)."""

import numpy as np
from numpy.typing import NDArray
from pxr import Usd, UsdGeom

# Row-vector rotation (p' = p @ R) of -90 degrees about X: +Z_stage -> +Y, +Y_stage -> -Z.
_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def stage_conversion(
    meters_per_unit: float, up_axis: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The 4x4 row-vector matrices between stage space and cm, Y up.

    Parameters
    ----------
    meters_per_unit : the stage's ``metersPerUnit`` (0.01 for centimetres).
    up_axis : the stage's ``upAxis``, ``"Y"`` or ``"Z"`` (a Z-up stage is turned -90
        degrees about X so that +Z of the stage becomes +Y).

    Returns
    -------
    C, C_inv : (4,4) float64. A stage point p maps to ``[p, 1] @ C`` in cm, Y up; a stage
        matrix M (row vectors) maps to ``C_inv @ M @ C``.

    Example
    -------
    >>> import numpy as np
    >>> C, C_inv = stage_conversion(1.0, "Z")  # metres, Z up
    >>> (np.array([[0.0, 0, 1, 1]]) @ C).tolist()  # 1 m up: 100 cm along Y
    [[0.0, 100.0, 0.0, 1.0]]
    >>> bool(np.allclose(C @ C_inv, np.eye(4)))
    True
    """
    mpu = float(meters_per_unit)
    if not np.isfinite(mpu) or mpu <= 0:
        raise ValueError(f"meters_per_unit must be a positive number, got {meters_per_unit!r}")
    axis = str(up_axis).upper()
    if axis not in ("Y", "Z"):
        raise ValueError(f"up_axis must be 'Y' or 'Z', got {up_axis!r}")
    C = np.eye(4)
    C[:3, :3] = (mpu / 0.01) * (_Z_TO_Y if axis == "Z" else np.eye(3))
    return C, np.linalg.inv(C)


def _stage_to_cm(stage: Usd.Stage) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """``stage_conversion`` for an open stage, plus the scale from stage units to cm."""
    mpu = UsdGeom.GetStageMetersPerUnit(stage)
    axis = "Z" if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z else "Y"
    C, Ci = stage_conversion(mpu, axis)
    return C, Ci, mpu / 0.01


def _gf_to_numpy(matrices) -> NDArray[np.float64]:
    """(J,4,4) float64 from a Vt.Matrix4dArray (or a sequence of Gf.Matrix4d)."""
    return np.array(matrices, dtype=np.float64).reshape(-1, 4, 4)
