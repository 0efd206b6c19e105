"""Build ``examples/shot/``: a 240-frame shot at 24 fps of the bundled mannequin in the shirt.

The shot strings together the rig's named poses (``rigs/makehuman.usda``, its SkelAnimation
``/Mannequin/Skeleton/Poses``): two and a half strides of walk, arms raised and held, the T
pose, a crouch held, a torso twist, back to rest. Between the keys every joint's rotation
follows a cubic Hermite (Catmull-Rom) spline of its unit quaternions, sign-aligned from key
to key (the shorter arc) and renormalised, and every translation the same spline of its
vectors: positions and velocities are continuous (piecewise slerp, the usual alternative,
has a velocity jump at every key). The tangent is zero at the first and last key and at a
key that repeats its neighbour (a hold), so a held pose does not drift.

Writes, deterministically (the same bytes on every run):

- ``shot_anim.usdc``: the SkelAnimation ``/Shot`` (the rig's joints; rotations and
  translations at frames 1-240, the rest scales), a crate layer (~0.4 MB);
- ``shot.usda``: the shirt example (``../shirt/shirt.usda``, sublayered: the mannequin and
  the sketch) with the animation referenced under the Skeleton as ``Shot`` and bound as its
  ``skel:animationSource``; frames 1-240 at 24 fps.

    python examples/shot/build_shot.py            # rebuild both files here
    python examples/shot/build_shot.py -o DIR     # elsewhere (a check of the shipped ones)

``usdgarment process examples/shot/shot.usda -o OUT`` then bakes the shirt's folds for the
240 frames.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RIG = HERE.parent.parent / "rigs" / "makehuman.usda"
RIG_ANIMATION = "/Mannequin/Skeleton/Poses"
FPS = 24.0
FIRST, LAST = 1, 240
# (frame, pose name of the rig) in time order; a name twice in a row is a hold.
KEYS = (
    (1, "rest"),
    (12, "walk_0"),
    (20, "walk_1"),
    (28, "walk_2"),
    (36, "walk_3"),
    (44, "walk_0"),
    (52, "walk_1"),
    (60, "walk_2"),
    (68, "walk_3"),
    (76, "walk_0"),
    (92, "rest"),
    (112, "arms_raised"),
    (124, "arms_raised"),
    (142, "t_pose"),
    (160, "rest"),
    (180, "knees_bent"),
    (192, "knees_bent"),
    (210, "rest"),
    (224, "torso_twist"),
    (240, "rest"),
)


def hermite_spline(key_times: np.ndarray, keys: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of ``keys`` (K, ...) at ``key_times`` (K,) increasing.

    Tangents: Catmull-Rom's ``(p[k+1] - p[k-1]) / (t[k+1] - t[k-1])``, zero at both ends and
    at a key equal to a neighbour. Returns (len(times), ...) float64; C1 in time.
    """
    key_times = np.asarray(key_times, np.float64)
    P = np.asarray(keys, np.float64)
    K = len(key_times)
    m = np.zeros_like(P)
    for k in range(1, K - 1):
        hold = np.array_equal(P[k], P[k - 1]) or np.array_equal(P[k], P[k + 1])
        if not hold:
            m[k] = (P[k + 1] - P[k - 1]) / (key_times[k + 1] - key_times[k - 1])
    times = np.asarray(times, np.float64)
    seg = np.clip(np.searchsorted(key_times, times, side="right") - 1, 0, K - 2)
    t0, t1 = key_times[seg], key_times[seg + 1]
    h = t1 - t0
    s = ((times - t0) / h).reshape(-1, *([1] * (P.ndim - 1)))
    hh = h.reshape(s.shape)
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * P[seg] + h10 * hh * m[seg] + h01 * P[seg + 1] + h11 * hh * m[seg + 1]


def quaternion_spline(key_times: np.ndarray, Q: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Unit quaternions (K, J, 4) at the keys -> (len(times), J, 4) unit quaternions.

    Each key is sign-aligned with the one before (q and -q are one rotation; the spline
    then takes the shorter arc), the components follow :func:`hermite_spline`, and the
    result is renormalised. The component order does not matter.
    """
    Q = np.array(Q, np.float64)
    Q /= np.linalg.norm(Q, axis=-1, keepdims=True)
    for k in range(1, len(Q)):
        flip = np.einsum("jc,jc->j", Q[k], Q[k - 1]) < 0
        Q[k, flip] *= -1.0
    out = hermite_spline(key_times, Q, times)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def rig_poses(rig: Path = RIG):
    """The rig's animation: (joints, {pose name: (rotations (J,4), translations (J,3))},
    scales (J,3)) from its SkelAnimation, poses named by ``customData["poseNames"]``."""
    from pxr import Usd, UsdSkel

    stage = Usd.Stage.Open(str(rig))
    anim = UsdSkel.Animation(stage.GetPrimAtPath(RIG_ANIMATION))
    names = list(anim.GetPrim().GetCustomDataByKey("poseNames"))
    codes = list(anim.GetPrim().GetCustomDataByKey("poseTimeCodes"))
    poses = {}
    for name, t in zip(names, codes, strict=True):
        R = np.asarray(anim.GetRotationsAttr().Get(t), np.float64)
        T = np.asarray(anim.GetTranslationsAttr().Get(t), np.float64)
        poses[name] = (R, T)
    scales = np.asarray(anim.GetScalesAttr().Get(codes[0]), np.float64)
    return list(anim.GetJointsAttr().Get()), poses, scales


def shot_samples(frames: np.ndarray, rig: Path = RIG):
    """(joints, rotations (T,J,4), translations (T,J,3), scales (J,3)) of the shot at the
    (fractional) frames ``frames`` (1-240): the splines through :data:`KEYS`."""
    joints, poses, scales = rig_poses(rig)
    key_times = np.array([f for f, _ in KEYS], np.float64)
    R = np.stack([poses[name][0] for _, name in KEYS])
    T = np.stack([poses[name][1] for _, name in KEYS])
    return (
        joints,
        quaternion_spline(key_times, R, frames),
        hermite_spline(key_times, T, frames),
        scales,
    )


def write_animation(path: Path, joints, rotations, translations, scales, frames) -> None:
    """The SkelAnimation ``/Shot`` as a crate layer (Sdf API: nothing composed)."""
    from pxr import Sdf, Vt

    layer = (
        Sdf.Layer.CreateNew(str(path)) if not path.exists() else Sdf.Layer.FindOrOpen(str(path))
    )
    layer.Clear()
    layer.pseudoRoot.SetInfo("metersPerUnit", 0.01)
    layer.pseudoRoot.SetInfo("upAxis", "Y")
    layer.timeCodesPerSecond = FPS
    layer.framesPerSecond = FPS
    layer.startTimeCode = float(frames[0])
    layer.endTimeCode = float(frames[-1])
    layer.defaultPrim = "Shot"
    prim = Sdf.CreatePrimInLayer(layer, Sdf.Path("/Shot"))
    prim.specifier = Sdf.SpecifierDef
    prim.typeName = "SkelAnimation"
    uniform = Sdf.VariabilityUniform
    attr = Sdf.AttributeSpec(prim, "joints", Sdf.ValueTypeNames.TokenArray, uniform)
    attr.default = Vt.TokenArray(joints)
    attr = Sdf.AttributeSpec(prim, "scales", Sdf.ValueTypeNames.Half3Array)
    attr.default = Vt.Vec3hArray.FromNumpy(np.asarray(scales, np.float16))
    rot = Sdf.AttributeSpec(prim, "rotations", Sdf.ValueTypeNames.QuatfArray).path
    tra = Sdf.AttributeSpec(prim, "translations", Sdf.ValueTypeNames.Float3Array).path
    for f, R, T in zip(frames, rotations, translations, strict=True):
        layer.SetTimeSample(rot, float(f), Vt.QuatfArray.FromNumpy(R.astype(np.float32)))
        layer.SetTimeSample(tra, float(f), Vt.Vec3fArray.FromNumpy(T.astype(np.float32)))
    layer.Save()


SHOT_USDA = """#usda 1.0
(
    defaultPrim = "Mannequin"
    doc = "The mannequin in the shirt, 240 frames at 24 fps; built by examples/shot/build_shot.py"
    endTimeCode = {last}
    framesPerSecond = 24
    metersPerUnit = 0.01
    startTimeCode = {first}
    subLayers = [
        @../shirt/shirt.usda@
    ]
    timeCodesPerSecond = 24
    upAxis = "Y"
)

over "Mannequin"
{{
    over "Skeleton"
    {{
        rel skel:animationSource = </Mannequin/Skeleton/Shot>

        def SkelAnimation "Shot" (
            prepend references = @./shot_anim.usdc@
        )
        {{
        }}
    }}
}}
"""


def build(outdir: Path = HERE) -> tuple[Path, Path]:
    """Write ``shot_anim.usdc`` and ``shot.usda`` into ``outdir``; returns their paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    frames = np.arange(FIRST, LAST + 1, dtype=np.float64)
    joints, R, T, S = shot_samples(frames)
    anim = outdir / "shot_anim.usdc"
    write_animation(anim, joints, R, T, S, frames)
    shot = outdir / "shot.usda"
    text = SHOT_USDA.format(first=FIRST, last=LAST)
    if outdir.resolve() != HERE:
        text = text.replace("@../shirt/shirt.usda@", f"@{(HERE.parent / 'shirt' / 'shirt.usda')}@")
    shot.write_text(text)
    return shot, anim


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--outdir", type=Path, default=HERE)
    args = parser.parse_args(argv)
    for path in build(args.outdir):
        print(path, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
