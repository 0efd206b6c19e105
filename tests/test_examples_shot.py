"""The shot shipped in ``examples/shot/`` (240 frames at 24 fps of the mannequin in the shirt)
and its build script's splines."""

import importlib.util

import numpy as np
import pytest
from pxr import Usd, UsdSkel

from usdgarment._resources import resource_dir
from usdgarment.usd import read_body, read_scene

SHOT = resource_dir("examples") / "shot"


@pytest.fixture(scope="module")
def build():
    spec = importlib.util.spec_from_file_location("build_shot", SHOT / "build_shot.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def shot():
    return read_scene(SHOT / "shot.usda")


def test_hermite_spline_interpolates_with_continuous_velocity(build):
    rng = np.random.default_rng(0)
    t_key = np.array([0.0, 3.0, 4.0, 9.0, 10.0])
    P = rng.normal(size=(5, 2, 3))
    P[3] = P[2]  # a hold
    np.testing.assert_allclose(build.hermite_spline(t_key, P, t_key), P, atol=1e-12)
    h = 1e-6
    for k in range(1, 4):  # velocity from the left equals velocity from the right
        left = (
            build.hermite_spline(t_key, P, [t_key[k]])
            - build.hermite_spline(t_key, P, [t_key[k] - h])
        ) / h
        right = (
            build.hermite_spline(t_key, P, [t_key[k] + h])
            - build.hermite_spline(t_key, P, [t_key[k]])
        ) / h
        np.testing.assert_allclose(left, right, atol=1e-4)
    # a hold does not drift, the ends start and stop at rest
    mid = build.hermite_spline(t_key, P, np.linspace(4.0, 9.0, 11))
    np.testing.assert_allclose(mid, np.repeat(P[2][None], 11, axis=0), atol=1e-12)
    v0 = (build.hermite_spline(t_key, P, [h]) - P[0]) / h
    assert np.abs(v0).max() < 1e-4


def test_quaternion_spline_is_unit_and_takes_the_short_arc(build):
    # a 170-degree turn about Y written with the second key's sign flipped
    half = np.radians(170.0) / 2
    q0 = np.array([[0.0, 0.0, 0.0, 1.0]])
    q1 = -np.array([[0.0, np.sin(half), 0.0, np.cos(half)]])
    Q = build.quaternion_spline(np.array([0.0, 1.0]), np.stack([q0, q1]), np.linspace(0, 1, 9))
    np.testing.assert_allclose(np.linalg.norm(Q, axis=-1), 1.0, atol=1e-12)
    angle = 2 * np.degrees(np.arccos(np.clip(np.abs(Q[:, 0, 3]), 0, 1)))
    assert np.all(np.diff(angle) > 0) and angle[-1] == pytest.approx(170.0)


def test_the_shot_is_240_frames_at_24_fps_with_the_shirt(shot):
    stage = Usd.Stage.Open(str(SHOT / "shot.usda"))
    assert stage.GetTimeCodesPerSecond() == 24.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1.0, 240.0)
    np.testing.assert_array_equal(shot.body.times, np.arange(1.0, 241.0))
    assert [s.prim for s in shot.sketches] == ["/Sketches/shirt"]
    assert shot.sketches[0].body == "/Mannequin"


def test_the_shipped_animation_is_what_the_script_builds(build):
    """The crate layer holds the splines through the rig's poses (float32)."""
    stage = Usd.Stage.Open(str(SHOT / "shot.usda"))
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/Mannequin/Skeleton/Shot"))
    frames = np.arange(1.0, 241.0)
    joints, R, T, _ = build.shot_samples(frames)
    assert list(anim.GetJointsAttr().Get()) == list(joints)
    for k in (0, 57, 128, 239):
        got = np.asarray(anim.GetRotationsAttr().Get(frames[k]))
        np.testing.assert_array_equal(got, R[k].astype(np.float32))
        got = np.asarray(anim.GetTranslationsAttr().Get(frames[k]))
        np.testing.assert_array_equal(got, T[k].astype(np.float32))


def test_key_frames_are_the_rig_poses_and_the_motion_is_smooth(build, shot):
    rig = read_body(resource_dir("rigs") / "makehuman.usda")
    body = shot.body
    for frame, name in build.KEYS:
        expected = rig.posed_points[rig.pose_names.index(name)]
        got = body.posed_points[int(frame) - 1]
        assert np.abs(got - expected).max() < 0.01, (frame, name)
    P = body.posed_points
    step = np.linalg.norm(np.diff(P, axis=0), axis=2).max(axis=1)
    accel = np.linalg.norm(np.diff(P, 2, axis=0), axis=2).max(axis=1)
    # A swinging foot reaches 7.5 cm per frame (1.8 m/s); its velocity changes by at most
    # 3 cm per frame at a heel strike: a third of its speed, not a reversal in one frame
    # (piecewise slerp through the same keys would change it abruptly at every key).
    assert step.max() < 10.0
    assert accel.max() < 4.0 and accel.max() < 0.5 * step.max()
    moving = step > 0.5
    assert moving.mean() > 0.7  # the body moves through most of the shot
