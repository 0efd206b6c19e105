"""Sewing patterns from the flattened panels (paper Sec. 4.4, Fig. 4; Sec. 6.1; Sec. 7).

``make_pattern`` turns one flattened panel into a labelled, grain-aligned ``Pattern``;
``make_pieces`` turns the patterns into the pieces a cutting room cuts (mirror pairs,
border kinds, allowances, labels); ``balance_notches`` / ``drill_holes`` give the match
marks; ``pack`` places all patterns in [0,1]^2 at one scale for ``st``; ``st_per_corner``,
``pattern_per_corner`` and ``stretch_per_face`` give the garment's primvar arrays;
``write_svg`` / ``write_pdf`` (pieces nested on sheets or a roll, ``nest``) /
``write_dxf`` (ASTM D6673 / AAMA) write the files to print, cut and sew;
``write_checker`` writes a texture that shows the UVs.
"""

from usdgarment.patterns.dxf import write_dxf
from usdgarment.patterns.nesting import Marker, nest
from usdgarment.patterns.notches import Notch, balance_notches, drill_holes
from usdgarment.patterns.pack import Packing, pack
from usdgarment.patterns.pattern import SEGMENT_KINDS, Pattern, Segment, make_pattern
from usdgarment.patterns.pdf import PAPERS, sheet_grid, write_pdf
from usdgarment.patterns.pieces import (
    DEFAULT_ALLOWANCES,
    EDGE_KINDS,
    Piece,
    edge_kinds,
    make_pieces,
    mirror_partner,
)
from usdgarment.patterns.primvars import pattern_per_corner, st_per_corner, stretch_per_face
from usdgarment.patterns.stretch import face_stretch
from usdgarment.patterns.svg import write_svg
from usdgarment.patterns.texture import write_checker

__all__ = [
    "DEFAULT_ALLOWANCES",
    "EDGE_KINDS",
    "PAPERS",
    "SEGMENT_KINDS",
    "Marker",
    "Notch",
    "Packing",
    "Pattern",
    "Piece",
    "Segment",
    "balance_notches",
    "drill_holes",
    "edge_kinds",
    "face_stretch",
    "make_pattern",
    "make_pieces",
    "mirror_partner",
    "nest",
    "pack",
    "pattern_per_corner",
    "sheet_grid",
    "st_per_corner",
    "stretch_per_face",
    "write_checker",
    "write_dxf",
    "write_pdf",
    "write_svg",
]
