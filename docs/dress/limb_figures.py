"""Render the long sleeve round the elbow and the trouser leg round the knee, posed, to
docs/dress/*.png.

    .venv/bin/python docs/dress/limb_figures.py            # elbows and knees
    .venv/bin/python docs/dress/limb_figures.py --options  # + longsleeve_options.png

``longsleeve_elbows.png``: the folds of ``usdgarment process`` (``Dressing`` defaults as
the pipeline builds it) on the left arm, front and side views of rest and elbows_bent,
body and folds. ``trouserleg_knees.png``: the same round the left knee for rest,
knees_bent, walk_0 and walk_2. ``--options`` adds ``longsleeve_options.png``: the long
sleeve with other ``Dressing`` options, one row each: ``subdiv=4``; ``sleeve_push=4``;
``subdiv=4, sleeve_push=2`` (cm). About a minute (the pipeline's set-up takes most of it).
"""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from usdgarment import resource_dir  # noqa: E402
from usdgarment.body.skinning import linear_blend_skin  # noqa: E402
from usdgarment.pipeline import run  # noqa: E402
from usdgarment.preview import render, save_png  # noqa: E402
from usdgarment.products import dressing_of, patterns_of  # noqa: E402

SKIN, CLOTH = (0.85, 0.74, 0.62), (0.35, 0.55, 0.9)
ELBOW = ("lowerarm_l", ("rest", "elbows_bent"))
KNEE = ("calf_l", ("rest", "knees_bent", "walk_0", "walk_2"))


def _joint(body, joint, k):
    j = body.joint(joint)
    return linear_blend_skin(
        body.bind_transforms[j : j + 1, 3, :3],
        np.array([[j]]),
        np.ones((1, 1)),
        body.skinning_transforms[k],
    )[0]


def _views(dr, body, joint=ELBOW, size=(420, 420)):
    """Front and side views 40 cm round ``joint`` = (joint name, poses)."""
    name_j, poses = joint
    ims = []
    for name in poses:
        k = list(body.pose_names).index(name)
        V = dr.pose(k)
        c = _joint(body, name_j, k)
        bounds = np.stack([c - 20.0, c + 20.0])
        meshes = [(body.posed_points[k], body.faces, SKIN), (V, dr.faces, CLOTH)]
        for view in ("front", "side"):
            ims.append(render(meshes, view=view, size=size, bounds=bounds))
    return np.concatenate(ims, axis=1)


def main(options: bool) -> None:
    trouser = run(resource_dir("examples") / "trouserleg" / "trouserleg.usda")
    patterns, _ = patterns_of(trouser)
    views = _views(dressing_of(trouser, patterns, None), trouser.body, KNEE, (360, 360))
    save_png(
        HERE / "trouserleg_knees.png",
        np.concatenate([views[:, : views.shape[1] // 2], views[:, views.shape[1] // 2 :]], axis=0),
    )
    result = run(resource_dir("examples") / "longsleeve" / "longsleeve.usda")
    patterns, _ = patterns_of(result)
    dr = dressing_of(result, patterns, None)
    body = result.body
    save_png(HERE / "longsleeve_elbows.png", _views(dr, body))
    if options:
        rows = []
        for kw in ({"subdiv": 4}, {"sleeve_push": 4.0}, {"subdiv": 4, "sleeve_push": 2.0}):
            rows.append(_views(dressing_of(result, patterns, None, **kw), body))
        save_png(HERE / "longsleeve_options.png", np.concatenate(rows, axis=0))


if __name__ == "__main__":
    main("--options" in sys.argv[1:])
