"""Plot of the developability / deviation trade-off over the iterations (paper Sec. 4)."""

from collections.abc import Sequence
from pathlib import Path
from typing import Any

_REQUIRED = ("iteration", "angle_defect_rms", "deviation_max", "deviation_rms")


def plot_tradeoff(
    history: Sequence[dict[str, Any]],
    path: str | Path,
    *,
    title: str = "Developable approximation",
) -> Path:
    """Write a PNG of developability and deviation against the iteration count.

    Paper Sec. 4: "the improvement comes at the expense of higher deviation from the
    original surface, thus it is up to user to decide on the right tradeoff". The top
    panel shows the angle-defect RMS (radians, log scale) and, when the entries carry
    ``l2_stretch`` (added by the caller after flattening, e.g. from a callback),
    ``l2_stretch − 1`` and, with ``l2_stretch_panel`` (dict panel name -> L2 stretch),
    one line per panel; the bottom panel the max and RMS distance from the input (cm).

    Parameters
    ----------
    history : sequence of dicts as returned by ``approximate_with_history`` (entry 0 the
        input), each with ``iteration``, ``angle_defect_rms``, ``deviation_max`` and
        ``deviation_rms``; optional ``l2_stretch`` and ``l2_stretch_panel``.
    path : where to write the PNG.
    title : figure title.

    Returns
    -------
    Path of the written PNG.

    Raises
    ------
    ValueError
        When history is empty or an entry lacks a required key.
    ImportError
        When matplotlib (an optional dependency) is not installed.

    Examples
    --------
    The history is checked before matplotlib is imported:

    >>> plot_tradeoff([{"iteration": 0, "angle_defect_rms": 0.1}], "tradeoff.png")
    Traceback (most recent call last):
    ...
    ValueError: history[0] lacks deviation_max, deviation_rms
    """
    if len(history) == 0:
        raise ValueError("history is empty")
    for i, entry in enumerate(history):
        missing = [k for k in _REQUIRED if k not in entry]
        if missing:
            raise ValueError(f"history[{i}] lacks {', '.join(missing)}")
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # optional dependency
        raise ImportError("plot_tradeoff needs matplotlib (pip install matplotlib)") from exc

    it = [int(h["iteration"]) for h in history]
    fig = Figure(figsize=(6.0, 5.0), dpi=120)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.semilogy(it, [h["angle_defect_rms"] for h in history], "o-", label="angle defect RMS")
    if all("l2_stretch" in h for h in history):
        excess = [max(float(h["l2_stretch"]) - 1.0, 1e-12) for h in history]
        per_panel = all("l2_stretch_panel" in h for h in history)
        label = "L2 stretch − 1 (worst panel)" if per_panel else "L2 stretch − 1"
        top.semilogy(it, excess, "s-", label=label)
    if all("l2_stretch_panel" in h for h in history):
        for name in history[0]["l2_stretch_panel"]:
            excess = [max(float(h["l2_stretch_panel"][name]) - 1.0, 1e-12) for h in history]
            top.semilogy(it, excess, ".--", label=f"L2 stretch − 1 ({name})")
    top.set_ylabel("developability (lower is better)")
    top.legend()
    top.grid(True, which="both", alpha=0.3)
    bottom.plot(it, [h["deviation_max"] for h in history], "o-", label="max")
    bottom.plot(it, [h["deviation_rms"] for h in history], "s-", label="RMS")
    bottom.set_ylabel("distance from input (cm)")
    bottom.set_xlabel("iterations")
    bottom.set_xticks(it)
    bottom.legend()
    bottom.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, format="png")
    return path
