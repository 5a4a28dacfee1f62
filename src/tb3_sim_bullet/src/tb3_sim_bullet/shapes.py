"""Shape and model descriptions shared by world files, SDF spawns and the robot (plain data, no PyBullet)."""
import math
from dataclasses import dataclass, field

from .transforms import IDENTITY_QUAT

SHAPE_KINDS = ("box", "cylinder", "sphere")
DEFAULT_COLOR = (0.75, 0.75, 0.75, 1.0)


@dataclass(frozen=True)
class Shape:
    """One primitive in its model's frame. Cylinders run along the shape's z axis (as in SDF and PyBullet)."""
    kind: str
    name: str = ""
    pos: tuple = (0.0, 0.0, 0.0)
    quat: tuple = IDENTITY_QUAT
    size: tuple = (0.0, 0.0, 0.0)  # box: full extents
    radius: float = 0.0            # cylinder, sphere
    length: float = 0.0            # cylinder
    collision: bool = True
    visual: bool = True
    color: tuple = DEFAULT_COLOR

    def half_diagonal(self):
        """Radius of a sphere about the shape centre that contains the shape."""
        if self.kind == "box":
            return 0.5 * math.sqrt(self.size[0] ** 2 + self.size[1] ** 2 + self.size[2] ** 2)
        if self.kind == "cylinder":
            return math.sqrt(self.radius ** 2 + (0.5 * self.length) ** 2)
        return self.radius

    def reach(self):
        """Farthest distance of any point of the shape from the model origin (an upper bound)."""
        return math.sqrt(self.pos[0] ** 2 + self.pos[1] ** 2 + self.pos[2] ** 2) + self.half_diagonal()


@dataclass(frozen=True)
class ModelSpec:
    """A model as loaded or spawned: name, initial world pose (x, y, z, qx, qy, qz, qw), shapes, optional motion, and
    the inertial and friction values that brake a set twist on a dynamic model (SDF defaults: 1 kg, Izz 1 kg m^2,
    mu 1; the centre of mass is the model origin)."""
    name: str
    pose: tuple = (0.0, 0.0, 0.0) + IDENTITY_QUAT
    static: bool = False
    shapes: tuple = field(default_factory=tuple)
    motion: object = None
    mass: float = 1.0
    izz: float = 1.0
    friction: float = 1.0

    def collision_shapes(self):
        return tuple(s for s in self.shapes if s.collision)

    def reach(self):
        """Farthest distance of any collision point from the model origin (0 for a model without collision)."""
        return max((s.reach() for s in self.collision_shapes()), default=0.0)
