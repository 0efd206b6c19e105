"""Procedural folds: diamond buckling geometry, fabrics and the buckling mesh (Sec. 5).

- :func:`fabric_lambda` (Eq. 7), :func:`diamond_count` (Eq. 8), :func:`diamond_size`
  (Eq. 5, 6, with Eq. 4 as the consistency relation);
- the fabric library: :func:`fabric`, :func:`fabric_names`, :func:`register_fabric`,
  :func:`load_fabrics`, :class:`Fabric`;
- :class:`BucklingMesh`: precomputed refinement of a control mesh of 9-point buckling
  patches, ``evaluate(control_points)`` per pose (Sec. 5.3, steps 1-6);
- :func:`cylinder`: the ideal buckled fabric tube (Fig. 6, Fig. 9);
"""

from usdgarment.folds.buckling_mesh import BucklingMesh, BucklingModes
from usdgarment.folds.cylinder import cylinder
from usdgarment.folds.diamond import diamond_count, diamond_size, fabric_lambda
from usdgarment.folds.fabrics import (
    DEFAULT_FABRIC,
    Fabric,
    fabric,
    fabric_names,
    load_fabrics,
    register_fabric,
)

__all__ = [
    "DEFAULT_FABRIC",
    "BucklingMesh",
    "BucklingModes",
    "Fabric",
    "cylinder",
    "diamond_count",
    "diamond_size",
    "fabric",
    "fabric_lambda",
    "fabric_names",
    "load_fabrics",
    "register_fabric",
]
