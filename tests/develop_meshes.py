"""Test meshes and oracles shared by the tests of usdgarment.develop (cones, cylinders,
planes, panel strips, a ball-shaped stand-in body)."""

import numpy as np

from usdgarment.develop._mesh import (
    angle_defects,
    face_normals,
    interior_vertices,
)


def grid_mesh(nu, nv):
    """Parameters (u, v) in [0,1]^2 on an nu x nv vertex grid and its triangles."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    idx = i * nv + j
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return i.ravel() / (nu - 1), j.ravel() / (nv - 1), F


def jittered(u, v, nu, nv, amount=0.3, seed=0):
    """Move interior grid parameters a little so that no two triangles are parallel."""
    rng = np.random.default_rng(seed)
    inner_u = (u > 0) & (u < 1)
    inner_v = (v > 0) & (v < 1)
    u = u + inner_u * rng.uniform(-amount, amount, len(u)) / (nu - 1)
    v = v + inner_v * rng.uniform(-amount, amount, len(v)) / (nv - 1)
    return u, v


def cone_mesh(theta_deg=70.0, nu=16, nv=8, jitter=True, arc=1.5):
    """Cone around +z whose normals make the angle theta with the axis; apex at 0."""
    half = np.pi / 2 - np.radians(theta_deg)
    u, v, F = grid_mesh(nu, nv)
    if jitter:
        u, v = jittered(u, v, nu, nv)
    phi, z = u * arc, 5.0 + 5.0 * v
    r = z * np.tan(half)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1), F


def cylinder_mesh(nu=16, nv=10, radius=5.0, height=8.0, arc=2.0, bump=0.0):
    u, v, F = grid_mesh(nu, nv)
    r = radius * (1.0 + bump * np.sin(3 * np.pi * u) * np.sin(2 * np.pi * v))
    phi = u * arc
    return np.stack([r * np.cos(phi), r * np.sin(phi), v * height], 1), F


def plane_mesh(nu=8, nv=8):
    u, v, F = grid_mesh(nu, nv)
    u, v = jittered(u, v, nu, nv)
    # A tilted plane through the origin with unit normal n.
    e1 = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
    e2 = np.array([0.0, 1.0, 0.0])
    return 10 * u[:, None] * e1 + 10 * v[:, None] * e2, F, np.cross(e1, e2)


def interior_rms(V, F, panels=None):
    panels = np.zeros(len(F), np.int64) if panels is None else panels
    mask = interior_vertices(F, panels, np.zeros((0, 2), np.int64), len(V))
    return np.sqrt(np.mean(angle_defects(V, F)[mask] ** 2))


def distinct_normals(V, F, R):
    n = np.round(face_normals(V, F), 9)
    return np.array([len(np.unique(n[R[t].indices], axis=0)) for t in range(len(F))])


def sphere_points(k):
    """k nearly uniform unit vectors (Fibonacci lattice)."""
    i = np.arange(k) + 0.5
    z = 1 - 2 * i / k
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def two_panel_strip():
    """A strip: faces with u < 1/2 on a cylinder (panel 0), the rest flat (panel 1).

    The flat part continues the cylinder's tangent plane at the seam column.
    """
    nu, nv = 13, 6
    u, v, F = grid_mesh(nu, nv)
    radius = 3.0
    s = (u - 0.5) * 2 * np.pi * radius * 0.5  # arc length from the seam
    phi = np.minimum(s, 0.0) / radius
    x = np.where(s < 0, radius * np.sin(phi), s)
    y = np.where(s < 0, radius * (1 - np.cos(phi)), 0.0)
    V = np.stack([x, y, 6.0 * v], 1)
    centre_u = u[F].mean(axis=1)
    panels = (centre_u > 0.5).astype(np.int64)
    seam = np.flatnonzero(np.isclose(u, 0.5))
    return V, F, panels, seam


def panel_seam_edges(F, panels):
    """Edges shared by faces of different panels."""
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    face = np.tile(np.arange(len(F)), 3)
    e = np.sort(e, axis=1)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    inv = inv.ravel()
    lo = np.full(len(uniq), 1 << 30)
    hi = np.full(len(uniq), -1)
    np.minimum.at(lo, inv, panels[face])
    np.maximum.at(hi, inv, panels[face])
    return uniq[lo != hi]


def random_soup(m=20, seed=0):
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(3 * m, 3))
    F = np.arange(3 * m).reshape(m, 3)
    axis = rng.normal(size=(m, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    n = face_normals(V, F)
    axis = np.where(np.sum(axis * n, axis=1, keepdims=True) < 0, -axis, axis)
    cos_theta = rng.uniform(-0.5, 0.5, m)
    return V, F, axis, cos_theta


def glue_oracle(F, P, pinned, Xp):
    """Eq. 3 written out with the fourth vertices as unknowns, solved densely."""
    n = int(F.max()) + 1
    m = len(F)
    rows, rhs = [], []
    for j in range(m):
        v1, v2, v3 = P[j]
        c = np.cross(v2 - v1, v3 - v1)
        v4 = v1 + c / np.sqrt(np.linalg.norm(c))
        Vinv = np.linalg.inv(np.stack([v4 - v1, v4 - v2, v4 - v3], 1))
        # For coordinate r: row r of (V~ V^-1) - e_r; V~[r, k] = x4 - x_k.
        for a in range(3):  # column of V~ V^-1
            row = np.zeros(n + m)
            for k in range(3):
                row[F[j, k]] -= Vinv[k, a]
                row[n + j] += Vinv[k, a]
            rows.append(row)
            rhs.append(np.eye(3)[a])
    A = np.array(rows)
    B = np.array(rhs)  # (3m, 3): column r is the target of coordinate r
    free = np.setdiff1d(np.arange(n + m), pinned)
    B = B - A[:, pinned] @ Xp
    X = np.zeros((n + m, 3))
    X[pinned] = Xp
    X[free] = np.linalg.lstsq(A[:, free], B, rcond=None)[0]
    return X[:n]


def hip_panel(nu=13, nv=16, bulge=2.5):
    """A hip-like panel: a surface of revolution about +y, 30 cm high, 1.6 rad of arc,
    radius 15 cm bulging by ``bulge`` cm at mid height (doubly curved, 2 cm edges)."""
    u, v, F = grid_mesh(nu, nv)
    r = 15.0 + bulge * np.sin(np.pi * v)
    phi = 1.6 * u
    return np.stack([r * np.sin(phi), 30.0 * v, r * np.cos(phi)], 1), F


class Ball:
    """Signed distance to a sphere of radius r about the origin (a stand-in body)."""

    def __init__(self, r):
        self.r = r

    def sample(self, P):
        return np.linalg.norm(P, axis=1) - self.r

    def gradient(self, P):
        return P / np.linalg.norm(P, axis=1, keepdims=True)
