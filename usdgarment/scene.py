"""What an input holds: a skinned body and the garment sketches drawn over it (plain data)."""

from dataclasses import dataclass

from usdgarment.body.body import Body
from usdgarment.sketch.strokes import Sketch


@dataclass(frozen=True, eq=False)
class Scene:
    """A body and its garment sketches, cm, Y up, the body facing +Z.

    Read from a stage by :func:`usdgarment.load` (``usdgarment.usd.read_scene``) or made of
    arrays: ``Scene(Body.from_arrays(V, F), (Sketch.from_arrays("skirt", strokes),))``.

    Attributes
    ----------
    body : the skinned mannequin.
    sketches : the GarmentSketch prims, in namespace order (may be empty).
    file : the stage's root layer ("" for a scene made in memory).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.body import capsule_body
    >>> capsule = capsule_body()
    >>> scene = ug.Scene(ug.Body.from_arrays(capsule.points, capsule.faces), ())
    >>> scene.body.points.shape, scene.sketches
    ((868, 3), ())
    """

    body: Body
    sketches: tuple[Sketch, ...]
    file: str = ""

    def sketch(self, name: str | None = None) -> Sketch:
        """The sketch named ``name`` (its name or prim path), else the first one.

        Raises ``KeyError`` when there is no such sketch.
        """
        for sk in self.sketches:
            if name is None or name in (sk.name, sk.prim):
                return sk
        raise KeyError(name)
