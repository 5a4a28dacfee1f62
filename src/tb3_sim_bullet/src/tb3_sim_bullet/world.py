"""World files (YAML): models made of boxes / cylinders / spheres, scripted motions, robot spawn, tracked obstacles.

The format is described in ../../worlds/README.md. Every error is a WorldError naming the file and the field, e.g.
``stage_9.yaml: models[1].shapes[0].radius: must be a number > 0, got -1``.
"""
import math
import os
import re
from dataclasses import dataclass, replace

from . import paths
from .clock import seconds_to_ticks
from .datafile import Reader, read_yaml
from .errors import RobotError, WorldError
from .generate import expand
from .motions import Kicks, Rotate, Waypoints
from .robot import ROBOT_MODELS, get_robot
from .shapes import DEFAULT_COLOR, ModelSpec, Shape
from .transforms import pose_compose, quat_from_yaw, yaw_from_quat

__all__ = ["World", "RobotSpec", "Tracked", "WorldError", "load_world"]


@dataclass(frozen=True)
class RobotSpec:
    name: str
    model: str
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Tracked:
    label: str
    model: str
    offset: tuple  # (dx, dy) in the model frame
    radius: float


@dataclass(frozen=True)
class World:
    name: str
    path: str
    models: tuple  # ModelSpec, in file order
    robot: RobotSpec
    tracked: tuple = ()

    def model(self, name):
        for m in self.models:
            if m.name == name:
                return m
        raise KeyError(name)

    def tracked_obstacles(self):
        """[(label, model_name, (dx, dy))]: the obstacle points written to step files, in their fixed order."""
        return [(t.label, t.model, t.offset) for t in self.tracked]

    def geometry(self):
        """JSON-able shapes at their initial pose, for drawing (boxes, the boxes of a non-static model and every
        cylinder with their model, and the tracked obstacles: label, radius, the model carrying it and its offset in
        that model's frame)."""
        boxes, cylinders = [], []
        for m in self.models:
            for s in m.collision_shapes():
                p = pose_compose(m.pose, s.pos + s.quat)
                if s.kind == "box":
                    box = {"center": [p[0], p[1]], "size": [s.size[0], s.size[1]], "yaw": yaw_from_quat(p[3:7])}
                    if not m.static:  # a box that may move names its model, as cylinders do (static ones do not)
                        box["model"] = m.name
                    boxes.append(box)
                elif s.kind in ("cylinder", "sphere"):
                    cylinders.append({"center": [p[0], p[1]], "radius": s.radius, "model": m.name})
        return {"boxes": boxes, "cylinders": cylinders,
                "tracked": [{"label": t.label, "radius": t.radius, "model": t.model, "offset": list(t.offset)}
                            for t in self.tracked]}

    def with_robot_model(self, model):
        """A copy with another robot model (the launch files' `model`, TURTLEBOT3_MODEL). The robot's name follows
        the model when it is the old model's Gazebo name (turtlebot3_burger -> turtlebot3_waffle_pi); a name the
        world gave otherwise is kept. RobotError for an unknown model."""
        r = self.robot
        new = get_robot(model)
        if new.name == r.model:
            return self
        name = new.gazebo_name if r.name == get_robot(r.model).gazebo_name else r.name
        if any(m.name == name for m in self.models):
            raise RobotError(f"{os.path.basename(self.path)}: robot {new.name!r}: a world model is already named "
                             f"{name!r}")
        return replace(self, robot=replace(r, model=new.name, name=name))

    def with_robot_pose(self, x=None, y=None, yaw=None):
        """A copy with another robot spawn pose (the launch files' x_pos / y_pos)."""
        r = self.robot
        return replace(self, robot=replace(r, x=r.x if x is None else float(x), y=r.y if y is None else float(y),
                                           yaw=r.yaw if yaw is None else float(yaw)))


def load_world(name_or_path, generate_seed=None):
    """Load `stage_1`..`stage_4` (or any name in worlds/) or a path to a YAML world file; `NAME:VARIANT` (or
    `PATH:VARIANT`) applies one of the file's named `variants` (e.g. `stage_3:kinematic`). A world with a `generate`
    block takes another seed as `NAME:seed=N` (after a variant: `NAME:VARIANT:seed=N`) or `generate_seed=N`; its name
    then ends in `:seed=N`."""
    if isinstance(name_or_path, World):
        if generate_seed is not None:
            raise WorldError(f"{name_or_path.name}: generate_seed: a loaded World cannot be generated again")
        return name_or_path
    s, variant, seed = _split_world_name(str(name_or_path))
    if generate_seed is not None:
        given = _check_seed(generate_seed, s)
        if seed is not None and seed != given:
            raise WorldError(f"{s}: seed={seed} in the name and generate_seed={given} disagree")
        seed = given
    if re.fullmatch(r"[A-Za-z0-9_\-]+", s):
        path = paths.world_file(s)
        if not os.path.isfile(path):
            raise WorldError(f"{s}: no such world (known: {', '.join(paths.world_names())}; "
                             "or give a path to a .yaml file)")
    else:
        path = s
    fname = os.path.basename(path)
    data = read_yaml(path, WorldError, "world file")
    return _Parser(fname, path).world(data, variant, seed)


def _split_world_name(s):
    """`NAME[:VARIANT][:seed=N]` -> (NAME, VARIANT or None, N or None); a path that exists is taken whole."""
    if os.path.exists(s):
        return s, None, None
    seed = None
    m = re.fullmatch(r"(.+):seed=(.*)", s)
    if m:
        s, seed = m.group(1), _check_seed(m.group(2), m.group(1))
    variant = None
    m = re.fullmatch(r"(.+?):([A-Za-z0-9_\-]+)", s)
    if m and not os.path.exists(s):
        s, variant = m.group(1), m.group(2)
    return s, variant, seed


def _check_seed(value, where):
    """A generate seed: an integer >= 0 (an int, or its decimal digits in a world name)."""
    if isinstance(value, str) and re.fullmatch(r"[0-9]+", value):
        return int(value)
    if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
        return value
    raise WorldError(f"{where}: seed: the generate seed must be an integer >= 0, got {value!r}")


class _Parser(Reader):
    error = WorldError

    # -- the schema -----------------------------------------------------------------------------------------------
    def world(self, data, variant=None, seed=None):
        if data is None:
            self.fail("(top level)", "the file is empty")
        self.mapping(data, "", required=("robot", "models"),
                     optional=("name", "description", "tracked", "variants", "generate"))
        name = self.name(data, "name", "", default=os.path.splitext(self.fname)[0])
        robot = self.robot(data["robot"])
        if not isinstance(data["models"], list):
            self.fail("models", f"must be a list, got {type(data['models']).__name__}")
        data = self.generated(data, robot, seed)
        overrides = self.variant(data, variant)
        if variant is not None:
            name = f"{name}:{variant}"
        if seed is not None:
            name = f"{name}:seed={seed}"
        models = []
        seen = {robot.name: "robot.name"}
        for i, m in enumerate(data["models"]):
            if isinstance(m, dict) and m.get("name") in overrides:
                m = dict(m, **overrides[m["name"]])
            spec = self.model(m, f"models[{i}]")
            if spec.name in seen:
                self.fail(f"models[{i}].name", f"duplicate name {spec.name!r} (also {seen[spec.name]})")
            seen[spec.name] = f"models[{i}].name"
            models.append(spec)
        tracked = self.tracked(data.get("tracked", []), models)
        return World(name=name, path=os.path.abspath(self.path), models=tuple(models), robot=robot, tracked=tracked)

    def generated(self, data, robot, seed):
        """`data` with the models its `generate` block makes appended (generate.py); the block's seed, or `seed`."""
        if "generate" not in data:
            if seed is not None:
                self.fail("generate", f"missing: seed={seed} is given, but the world generates nothing")
            return data
        model = expand(self, data["generate"], (robot.x, robot.y), seed)
        return dict(data, models=list(data["models"]) + [model])

    def variant(self, data, variant):
        """{model name: {field: value}} of the chosen variant ({} for none); each variant overrides model fields."""
        variants = data.get("variants", {})
        if not isinstance(variants, dict):
            self.fail("variants", "must be a mapping of variant name -> {model name: {field: value}}")
        names = {m.get("name") for m in data["models"] if isinstance(m, dict)}
        for vname, v in variants.items():
            if not isinstance(v, dict):
                self.fail(f"variants.{vname}", "must be a mapping of model name -> {field: value}")
            for mname, fields in v.items():
                if mname not in names:
                    self.fail(f"variants.{vname}.{mname}", "no model of that name in models")
                if not isinstance(fields, dict) or "name" in fields:
                    self.fail(f"variants.{vname}.{mname}", "must be a mapping of model fields (other than name)")
        if variant is None:
            return {}
        if variant not in variants:
            known = ", ".join(sorted(variants)) or "none"
            self.fail("variants", f"no variant named {variant!r} (known: {known})")
        return variants[variant]

    def robot(self, node):
        self.mapping(node, "robot", required=("pose",), optional=("name", "model"))
        model = self.name(node, "model", "robot", default="burger")
        if model not in ROBOT_MODELS:
            self.fail("robot.model", f"unknown robot model {model!r} (known: {', '.join(sorted(ROBOT_MODELS))})")
        pose = self.mapping(node["pose"], "robot.pose", optional=("x", "y", "yaw", "yaw_deg"))
        default_name = ROBOT_MODELS[model].gazebo_name
        return RobotSpec(name=self.name(node, "name", "robot", default=default_name), model=model,
                         x=self.number(pose, "x", "robot.pose", default=0.0),
                         y=self.number(pose, "y", "robot.pose", default=0.0), yaw=self.yaw(pose, "robot.pose"))

    def model(self, node, field):
        self.mapping(node, field, required=("name",),
                     optional=("static", "pose", "shapes", "motion", "mass", "izz", "friction"))
        name = self.name(node, "name", field)
        static = self.boolean(node, "static", field, False)
        pose = self.mapping(node.get("pose", {}), f"{field}.pose", optional=("x", "y", "z", "yaw", "yaw_deg"))
        f = f"{field}.pose"
        world_pose = (self.number(pose, "x", f, 0.0), self.number(pose, "y", f, 0.0), self.number(pose, "z", f, 0.0)) \
            + quat_from_yaw(self.yaw(pose, f))
        shapes_node = node.get("shapes", [])
        if not isinstance(shapes_node, list):
            self.fail(f"{field}.shapes", "must be a list")
        shapes = tuple(self.shape(s, f"{field}.shapes[{j}]", j) for j, s in enumerate(shapes_node))
        names = [s.name for s in shapes]
        for j, n in enumerate(names):
            if names.index(n) != j:
                self.fail(f"{field}.shapes[{j}].name", f"duplicate shape name {n!r}")
        motion = None
        if "motion" in node:
            if static:
                self.fail(f"{field}.motion", "a static model cannot have a motion (set static: false)")
            motion = self.motion(node["motion"], f"{field}.motion")
        return ModelSpec(name=name, pose=world_pose, static=static, shapes=shapes, motion=motion,
                         mass=self.number(node, "mass", field, default=1.0, positive=True),
                         izz=self.number(node, "izz", field, default=1.0, positive=True),
                         friction=self.number(node, "friction", field, default=1.0, nonneg=True))

    def shape(self, node, field, index):
        self.mapping(node, field, required=("type", "pos"),
                     optional=("name", "size", "radius", "length", "yaw", "yaw_deg", "collision", "visual", "color"))
        kind = node["type"]
        if kind not in ("box", "cylinder", "sphere"):
            self.fail(f"{field}.type", f"unknown shape type {kind!r} (known: box, cylinder, sphere)")
        name = self.name(node, "name", field, default=f"{kind}_{index}")
        pos = self.vector(node, "pos", field, 3)
        quat = quat_from_yaw(self.yaw(node, field))
        kw = {}
        if kind == "box":
            kw["size"] = self.vector(node, "size", field, 3, positive=True)
            for k in ("radius", "length"):
                if k in node:
                    self.fail(f"{field}.{k}", "not a box field (a box has size: [lx, ly, lz])")
        else:
            if "size" in node:
                self.fail(f"{field}.size",
                          f"not a {kind} field (use radius{' and length' if kind == 'cylinder' else ''})")
            kw["radius"] = self.number(node, "radius", field, positive=True)
            if kind == "cylinder":
                kw["length"] = self.number(node, "length", field, positive=True)
            elif "length" in node:
                self.fail(f"{field}.length", "not a sphere field")
        color = self.vector(node, "color", field, 4, default=DEFAULT_COLOR)
        return Shape(kind, name, pos=pos, quat=quat, collision=self.boolean(node, "collision", field, True),
                     visual=self.boolean(node, "visual", field, True), color=color, **kw)

    def motion(self, node, field):
        if not isinstance(node, dict) or "type" not in node:
            self.fail(f"{field}.type", "missing (rotate, kicks or waypoints)")
        kind = node["type"]
        if kind == "rotate":
            self.mapping(node, field, required=("type", "rate"), optional=("center",))
            return Rotate(center=self.vector(node, "center", field, 2, default=(0.0, 0.0)),
                          rate=self.number(node, "rate", field))
        if kind == "kicks":
            self.mapping(node, field, required=("type", "rate", "period"))
            return Kicks(rate=self.number(node, "rate", field),
                         period=self.number(node, "period", field, positive=True))
        if kind == "waypoints":
            self.mapping(node, field, required=("type", "period", "tolerance", "start", "steps"))
            period = self.number(node, "period", field, positive=True)
            try:
                seconds_to_ticks(period, "period")
            except ValueError as e:
                self.fail(f"{field}.period", str(e))
            steps = node["steps"]
            if not isinstance(steps, list) or not steps:
                self.fail(f"{field}.steps", "must be a non-empty list of [dx, dy, target_x, target_y]")
            rows = []
            for i, row in enumerate(steps):
                if not isinstance(row, list) or len(row) != 4:
                    self.fail(f"{field}.steps[{i}]", f"must be [dx, dy, target_x, target_y], got {row!r}")
                for j, x in enumerate(row):
                    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                        self.fail(f"{field}.steps[{i}][{j}]", f"must be a finite number, got {x!r}")
                rows.append(tuple(float(x) for x in row))
            return Waypoints(period=period, tolerance=self.number(node, "tolerance", field, positive=True),
                             start=self.vector(node, "start", field, 2), steps=tuple(rows))
        self.fail(f"{field}.type", f"unknown motion type {kind!r} (known: rotate, kicks, waypoints)")

    def tracked(self, node, models):
        if not isinstance(node, list):
            self.fail("tracked", "must be a list")
        by_name = {m.name: m for m in models}
        out, labels = [], set()
        for i, t in enumerate(node):
            f = f"tracked[{i}]"
            self.mapping(t, f, required=("label", "model"), optional=("shape",))
            label = self.name(t, "label", f)
            if label in labels:
                self.fail(f"{f}.label", f"duplicate label {label!r}")
            labels.add(label)
            mname = self.name(t, "model", f)
            if mname not in by_name:
                self.fail(f"{f}.model", f"no model named {mname!r} in models")
            s = self.tracked_shape(t, f, by_name[mname])
            out.append(Tracked(label=label, model=mname, offset=(s.pos[0], s.pos[1]), radius=_plan_radius(s)))
        return tuple(out)

    def tracked_shape(self, t, f, m):
        """The shape a tracked entry names, else the model's one round shape, else (no round shape) its one box."""
        round_shapes = [s for s in m.collision_shapes() if s.kind in ("cylinder", "sphere")]
        boxes = [s for s in m.collision_shapes() if s.kind == "box"]
        if "shape" in t:
            sname = self.name(t, "shape", f)
            shapes = [s for s in round_shapes + boxes if s.name == sname]
            if not shapes:
                self.fail(f"{f}.shape", f"model {m.name!r} has no cylinder, sphere or box named {sname!r}")
            return shapes[0]
        if len(round_shapes) == 1:
            return round_shapes[0]
        if not round_shapes and len(boxes) == 1:
            return boxes[0]
        self.fail(f"{f}.shape", f"model {m.name!r} has {len(round_shapes)} round shapes: name one")


def _plan_radius(s):
    """A tracked shape's radius in plan view: a box's is its half diagonal (the circle around it)."""
    if s.kind == "box":
        return 0.5 * math.hypot(s.size[0], s.size[1])
    return s.radius
