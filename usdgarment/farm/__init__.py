"""Farm engines for ``usdgarment bake``: frames of the approved garment spread over Dask
workers (:func:`bake_on_dask`) or written as an OpenCue job (:func:`opencue_job`)."""

from usdgarment.farm.dask_bake import bake_chunk, bake_on_dask, chunks_of
from usdgarment.farm.opencue_job import opencue_job

__all__ = ["bake_chunk", "bake_on_dask", "chunks_of", "opencue_job"]
