"""Render the posed garments with folds (usdgarment.dress, Sec. 6.2) to docs/dress/*.png.

    .venv/bin/python docs/dress/make_figures.py

Each figure is a strip of front views (numpy rasteriser, flat shading) sharing one framing.
"""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))
sys.path.insert(0, str(HERE.parents[1] / "benchmarks"))

from bench_dress import dress_inputs  # noqa: E402

from usdgarment.body.skinning import linear_blend_skin  # noqa: E402
from usdgarment.preview import render, save_png  # noqa: E402
from usdgarment.products import dressing_of  # noqa: E402

SKIN, CLOTH = (0.85, 0.74, 0.62), (0.35, 0.55, 0.9)


def _strip(dr, body, poses, bounds=None, size=(420, 620), view="front"):
    ims = []
    for name in poses:
        k = list(body.pose_names).index(name)
        V = dr.pose(k)
        ims.append(
            render(
                [(body.posed_points[k], body.faces, SKIN), (V, dr.faces, CLOTH)],
                view=view,
                size=size,
                bounds=bounds,
            )
        )
    return np.concatenate(ims, axis=1)


def _around(body, joint, pose, half):
    k = list(body.pose_names).index(pose)
    j = body.joint(joint)
    p = linear_blend_skin(
        body.bind_transforms[j : j + 1, 3, :3],
        np.array([[j]]),
        np.ones((1, 1)),
        body.skinning_transforms[k],
    )[0]
    return np.stack([p - half, p + half])


def _dress(name, **options):
    """The example made by the pipeline and dressed as ``process`` does, with ``options``
    for ``Dressing``; returns (body, dressing, make another dressing)."""
    result, pats = dress_inputs(name)

    def make(**kw):
        return dressing_of(result, pats, None, **kw)

    return result.body, make(**options), make


def all_poses(dr, body, path):
    """Every pose of the mannequin, front (top row) and side (bottom row), one framing."""
    box = np.array([[-95.0, 50.0, -60.0], [95.0, 200.0, 60.0]])
    rows = [
        _strip(dr, body, body.pose_names, box, size=(190, 250), view=v) for v in ("front", "side")
    ]
    save_png(path, np.concatenate(rows, axis=0))


def raised(dr, body, path):
    """The shirt's upper body in rest, arms_raised, t_pose and walk_0, front (top row) and
    side (bottom row): where the sleeves must sit round the arms."""
    box = np.array([[-75.0, 80.0, -45.0], [75.0, 190.0, 45.0]])
    poses = ["rest", "arms_raised", "t_pose", "walk_0"]
    rows = [_strip(dr, body, poses, box, size=(360, 300), view=v) for v in ("front", "side")]
    save_png(path, np.concatenate(rows, axis=0))


def main():
    body, dr, make = _dress("shirt")
    all_poses(dr, body, HERE / "shirt_all_poses.png")
    raised(dr, body, HERE / "shirt_raised.png")
    whole = np.array([[-60.0, 60.0, -30.0], [60.0, 170.0, 40.0]])
    save_png(
        HERE / "shirt_poses.png",
        _strip(dr, body, ["rest", "elbows_bent", "torso_twist", "arms_raised"], whole),
    )
    arm = _around(body, "upperarm_l", "rest", np.array([22.0, 22.0, 30.0])) + [[8, -8, 0]]
    pushed = make(sleeve_push=6.0)
    save_png(
        HERE / "shirt_sleeve_push.png",
        np.concatenate(
            [
                _strip(dr, body, ["rest", "elbows_bent"], arm, size=(450, 450)),
                _strip(pushed, body, ["rest", "elbows_bent"], arm, size=(450, 450)),
            ],
            axis=1,
        ),
    )
    save_png(
        HERE / "shirt_twist.png",
        _strip(
            dr,
            body,
            ["rest", "torso_twist"],
            np.array([[-35.0, 80.0, -30.0], [35.0, 150.0, 40.0]]),
            size=(500, 500),
        ),
    )
    body, dr, _ = _dress("pantleg")
    save_png(
        HERE / "pantleg_knee.png",
        _strip(
            dr,
            body,
            ["rest", "knees_bent", "walk_0", "walk_2"],
            np.array([[-20.0, 20.0, -30.0], [45.0, 110.0, 50.0]]),
            size=(420, 560),
        ),
    )
    body, _, make = _dress("skirt")
    ims = []
    for grav in (0.0, 0.6):
        dr = make(gravity=grav)
        ims.append(
            _strip(
                dr,
                body,
                ["rest", "torso_twist"],
                np.array([[-40.0, 40.0, -30.0], [40.0, 120.0, 40.0]]),
                size=(400, 400),
            )
        )
    save_png(HERE / "skirt_gravity.png", np.concatenate(ims, axis=1))


if __name__ == "__main__":
    main()
