"""SVG path data and transforms to polylines: lines, arcs and Bezier curves flattened.

Follows the SVG 1.1 path grammar (commands M L H V C S Q T A Z, absolute and relative,
implicit repeats; arc flags separated by spaces or commas) and its arc implementation
notes (endpoint to centre parameterisation, radii scaled up when too small). Curves are
flattened adaptively: a cubic or quadratic Bezier is split at its midpoint until its
control polygon lies within ``tolerance`` of the chord (the curve lies inside its control
polygon's hull, so the polyline is within ``tolerance`` of the curve); an elliptical arc
gets as many chords as keep the sagitta of its larger radius under ``tolerance``.
Straight segments are kept exactly.
"""

import math
import re

import numpy as np
from numpy.typing import NDArray

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TOKEN = re.compile(rf"([MmLlHhVvCcSsQqTtAaZz])|({_NUMBER})|([\s,]+)|(.)")
_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}
_MAX_DEPTH = 16


class PathError(ValueError):
    """Malformed path data or transform (the message says where)."""


def _tokens(d: str) -> list:
    out = []
    for m in _TOKEN.finditer(d):
        cmd, num, _, bad = m.groups()
        if bad is not None:
            raise PathError(f"unexpected character {bad!r} at offset {m.start()}")
        if cmd is not None:
            out.append(cmd)
        elif num is not None:
            out.append(float(num))
    return out


def flatten_path(d: str, tolerance: float) -> list[tuple[NDArray[np.float64], bool]]:
    """Polylines of the path data ``d``, one per subpath.

    Parameters
    ----------
    d : the ``d`` attribute of an SVG ``<path>``.
    tolerance : largest distance of the polyline from a curve, in the units of ``d``.

    Returns
    -------
    list of ``(P, closed)``: P (k,2) float64 points of a subpath (consecutive duplicates
    removed), ``closed`` True when the subpath ends with Z (P then does not repeat its
    first point).

    Raises
    ------
    PathError : malformed data (a missing argument, no initial moveto, a bad character).

    Example
    -------
    >>> [(P.tolist(), closed) for P, closed in flatten_path("M 0 0 L 10 0 L 10 5 Z", 0.1)]
    [([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]], True)]
    """
    if not tolerance > 0:
        raise ValueError(f"tolerance must be positive, got {tolerance}")
    toks = _tokens(d)
    subpaths: list[tuple[list, bool]] = []
    cur: list | None = None
    pos = np.zeros(2)
    start = np.zeros(2)
    last_ctrl = None  # reflected control point for S / T
    last_cmd = ""
    cmd = None
    k = 0
    if toks and (not isinstance(toks[0], str) or toks[0] not in "Mm"):
        raise PathError("path data must start with a moveto (M or m)")
    while k < len(toks):
        t = toks[k]
        if isinstance(t, str):
            cmd = t
            k += 1
        elif cmd is None:
            raise PathError("path data must start with a moveto (M or m)")
        up = cmd.upper()
        rel = cmd != up
        if up == "Z":
            if cur is not None:
                subpaths.append((cur, True))
                cur = None
            pos = start.copy()
            last_ctrl, last_cmd = None, "Z"
            if k < len(toks) and not isinstance(toks[k], str):
                raise PathError("numbers after Z: start the next subpath with M")
            continue
        n = _ARGS[up]
        args = toks[k : k + n]
        if len(args) < n or any(isinstance(a, str) for a in args):
            raise PathError(f"command {cmd} needs {n} numbers at token {k}")
        k += n
        base = pos if rel else np.zeros(2)
        if up == "M":
            if cur is not None:
                subpaths.append((cur, False))
            pos = base + args
            start = pos.copy()
            cur = [pos.copy()]
            cmd = "l" if rel else "L"  # further pairs are implicit linetos
            last_ctrl, last_cmd = None, "M"
            continue
        if cur is None:  # a drawing command after Z continues from the subpath's start
            cur = [pos.copy()]
        if up in ("L", "H", "V"):
            if up == "L":
                pos = base + args
            elif up == "H":
                pos = np.array([args[0] + (pos[0] if rel else 0.0), pos[1]])
            else:
                pos = np.array([pos[0], args[0] + (pos[1] if rel else 0.0)])
            cur.append(pos.copy())
            last_ctrl = None
        elif up in ("C", "S"):
            if up == "C":
                c1 = base + args[0:2]
                c2, end = base + args[2:4], base + args[4:6]
            else:
                c1 = 2 * pos - last_ctrl if last_cmd in ("C", "S") else pos.copy()
                c2, end = base + args[0:2], base + args[2:4]
            _cubic(cur, pos, c1, c2, end, tolerance, 0)
            last_ctrl, pos = c2, end
        elif up in ("Q", "T"):
            if up == "Q":
                c, end = base + args[0:2], base + args[2:4]
            else:
                c = 2 * pos - last_ctrl if last_cmd in ("Q", "T") else pos.copy()
                end = base + args[0:2]
            # a quadratic is the cubic with control points 2/3 of the way to c
            _cubic(cur, pos, pos + 2 / 3 * (c - pos), end + 2 / 3 * (c - end), end, tolerance, 0)
            last_ctrl, pos = c, end
        else:  # A
            rx, ry, phi, large, sweep = args[0:5]
            end = base + args[5:7]
            _arc(cur, pos, abs(rx), abs(ry), phi, large != 0, sweep != 0, end, tolerance)
            pos = end
            last_ctrl = None
        last_cmd = up
    if cur is not None:
        subpaths.append((cur, False))
    out = []
    for pts, closed in subpaths:
        P = _dedupe(np.array(pts, dtype=np.float64))
        if closed and len(P) > 1 and np.allclose(P[0], P[-1], rtol=0, atol=1e-9):
            P = P[:-1]
        out.append((P, closed))
    return out


def _dedupe(P: NDArray) -> NDArray:
    if len(P) < 2:
        return P
    keep = np.r_[True, np.any(np.abs(np.diff(P, axis=0)) > 1e-12, axis=1)]
    return P[keep]


def _cubic(out: list, p0, p1, p2, p3, tol: float, depth: int) -> None:
    chord = p3 - p0
    L = math.hypot(*chord)
    if L > 1e-12:
        d1 = abs(chord[0] * (p1 - p0)[1] - chord[1] * (p1 - p0)[0]) / L
        d2 = abs(chord[0] * (p2 - p0)[1] - chord[1] * (p2 - p0)[0]) / L
        # control points beyond the chord's ends also bulge the curve
        t1 = np.dot(p1 - p0, chord) / L**2
        t2 = np.dot(p2 - p0, chord) / L**2
        flat = max(d1, d2) <= tol and -tol / L <= min(t1, t2) and max(t1, t2) <= 1 + tol / L
    else:
        flat = max(math.hypot(*(p1 - p0)), math.hypot(*(p2 - p0))) <= tol
    if flat or depth >= _MAX_DEPTH:
        out.append(np.asarray(p3, dtype=np.float64).copy())
        return
    a, b, c = 0.5 * (p0 + p1), 0.5 * (p1 + p2), 0.5 * (p2 + p3)
    ab, bc = 0.5 * (a + b), 0.5 * (b + c)
    m = 0.5 * (ab + bc)
    _cubic(out, p0, a, ab, m, tol, depth + 1)
    _cubic(out, m, bc, c, p3, tol, depth + 1)


def _arc(out: list, p0, rx, ry, phi_deg, large: bool, sweep: bool, p1, tol: float) -> None:
    """SVG 1.1 implementation notes F.6.5 (centre parameterisation) and F.6.6 (radii)."""
    if np.allclose(p0, p1, rtol=0, atol=1e-12):
        return
    if rx < 1e-12 or ry < 1e-12:
        out.append(np.asarray(p1, dtype=np.float64).copy())
        return
    phi = math.radians(phi_deg % 360.0)
    c, s = math.cos(phi), math.sin(phi)
    dx, dy = 0.5 * (p0 - p1)
    x1, y1 = c * dx + s * dy, -s * dx + c * dy
    lam = (x1 / rx) ** 2 + (y1 / ry) ** 2
    if lam > 1:
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
    num = rx**2 * ry**2 - rx**2 * y1**2 - ry**2 * x1**2
    den = rx**2 * y1**2 + ry**2 * x1**2
    coef = math.sqrt(max(num, 0.0) / den) if den > 0 else 0.0
    if large == sweep:
        coef = -coef
    cx1, cy1 = coef * rx * y1 / ry, -coef * ry * x1 / rx
    mx, my = 0.5 * (p0 + p1)
    cx, cy = c * cx1 - s * cy1 + mx, s * cx1 + c * cy1 + my

    def angle(ux, uy, vx, vy):
        return math.atan2(ux * vy - uy * vx, ux * vx + uy * vy)

    th1 = angle(1.0, 0.0, (x1 - cx1) / rx, (y1 - cy1) / ry)
    dth = angle((x1 - cx1) / rx, (y1 - cy1) / ry, (-x1 - cx1) / rx, (-y1 - cy1) / ry)
    if not sweep and dth > 0:
        dth -= 2 * math.pi
    elif sweep and dth < 0:
        dth += 2 * math.pi
    r = max(rx, ry)
    step = 2.0 * math.acos(max(-1.0, 1.0 - tol / r)) if tol < r else math.pi / 2
    n = max(1, math.ceil(abs(dth) / max(step, 1e-6)))
    for i in range(1, n):
        t = th1 + dth * i / n
        ex, ey = rx * math.cos(t), ry * math.sin(t)
        out.append(np.array([c * ex - s * ey + cx, s * ex + c * ey + cy]))
    out.append(np.asarray(p1, dtype=np.float64).copy())


_TRANSFORM = re.compile(r"\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*,?")


def parse_transform(text: str | None) -> NDArray[np.float64]:
    """The 3x3 affine matrix of an SVG ``transform`` attribute (identity for None or "").

    Points map as column vectors: ``[x', y', 1] = M @ [x, y, 1]``; a list of transforms
    composes left to right as SVG says (the rightmost applies first).

    Example
    -------
    >>> parse_transform("translate(10 5) scale(2)").tolist()
    [[2.0, 0.0, 10.0], [0.0, 2.0, 5.0], [0.0, 0.0, 1.0]]
    """
    M = np.eye(3)
    if not text:
        return M
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _TRANSFORM.match(text, pos)
        if m is None:
            raise PathError(f"cannot read the transform {text!r} at offset {pos}")
        name, raw = m.groups()
        try:
            v = [float(x) for x in re.split(r"[\s,]+", raw.strip()) if x]
        except ValueError:
            raise PathError(f"cannot read the numbers of {name}({raw})") from None
        M = M @ _one_transform(name, v, text)
        pos = m.end()
    return M


def _one_transform(name: str, v: list[float], text: str) -> NDArray[np.float64]:
    counts = {
        "matrix": (6,),
        "translate": (1, 2),
        "scale": (1, 2),
        "rotate": (1, 3),
        "skewX": (1,),
        "skewY": (1,),
    }
    if len(v) not in counts[name]:
        raise PathError(f"{name} takes {' or '.join(map(str, counts[name]))} numbers in {text!r}")
    T = np.eye(3)
    if name == "matrix":
        a, b, c, d, e, f = v
        T[:2] = [[a, c, e], [b, d, f]]
    elif name == "translate":
        T[0, 2], T[1, 2] = v[0], v[1] if len(v) > 1 else 0.0
    elif name == "scale":
        T[0, 0], T[1, 1] = v[0], v[1] if len(v) > 1 else v[0]
    elif name == "rotate":
        a = math.radians(v[0])
        R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        if len(v) == 3:
            Tp, Tm = np.eye(3), np.eye(3)
            Tp[:2, 2], Tm[:2, 2] = (v[1], v[2]), (-v[1], -v[2])
            R = Tp @ R @ Tm
        T = R
    elif name == "skewX":
        T[0, 1] = math.tan(math.radians(v[0]))
    else:
        T[1, 0] = math.tan(math.radians(v[0]))
    return T


def apply_transform(M: NDArray, P: NDArray) -> NDArray[np.float64]:
    """Points P (k,2) through the affine 3x3 matrix M."""
    P = np.asarray(P, dtype=np.float64)
    return P @ M[:2, :2].T + M[:2, 2]


def transform_scale(M: NDArray) -> float:
    """The largest stretch of the affine matrix M (its linear part's largest singular value)."""
    return float(np.linalg.svd(M[:2, :2], compute_uv=False)[0])
