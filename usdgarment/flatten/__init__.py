"""Flattening stage: unfold each developable panel into its sewing pattern (paper Sec. 4.4).

``abf(V, F) -> UV``: ABF++ (Sheffer, Lévy, Mogilnitsky, Bogomyakov 2005) for one
disk-topology panel, true size in the units of V. ``true_size(V, F, UV, sewn=...)``:
a pattern whose sewn edges keep their 3D lengths and whose area is the 3D area.
``one_blas_thread()``: a context manager, BLAS on one thread while it lasts (around
several unfoldings run on threads of their own).
"""

from usdgarment.flatten._solve import one_blas_thread
from usdgarment.flatten.abf import ABFInfo, abf, true_size

__all__ = ["ABFInfo", "abf", "one_blas_thread", "true_size"]
