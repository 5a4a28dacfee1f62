"""Parse the SDF a client spawns: one model of links with box / cylinder / sphere collisions and visuals.

Poses are composed model -> link -> collision/visual, so the shapes come out in the model frame. Anything the
simulator cannot represent (a mesh, a plane, an <include>, a nested model, a world) is a SimError, not a guess.
"""
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from .errors import SimError
from .shapes import DEFAULT_COLOR, Shape
from .transforms import IDENTITY_QUAT, normalize_quat, pose_compose, quat_from_rpy

_ORIGIN = (0.0, 0.0, 0.0) + IDENTITY_QUAT


@dataclass(frozen=True)
class SdfModel:
    name: str      # the name inside the SDF (the spawn request's name wins)
    pose: tuple    # the model's own <pose>
    static: bool
    shapes: tuple  # in the model frame


def parse_sdf(xml):
    if not isinstance(xml, str) or not xml.strip():
        raise SimError("SDF is empty")
    try:
        root = ET.fromstring(xml.strip())
    except ET.ParseError as e:
        raise SimError(f"malformed SDF XML: {e}") from None
    if root.tag == "sdf":
        if root.find("world") is not None:
            raise SimError("SDF holds a <world>; spawn expects a single <model>")
        models = root.findall("model")
        if len(models) != 1:
            raise SimError(f"SDF must hold exactly one <model>, found {len(models)}")
        model = models[0]
    elif root.tag == "model":
        model = root
    elif root.tag == "robot":
        raise SimError("this is URDF (<robot>), not SDF; only SDF models can be spawned")
    else:
        raise SimError(f"SDF root must be <sdf> or <model>, got <{root.tag}>")
    for bad in ("include", "model"):
        if model.find(bad) is not None:
            raise SimError(f"model {model.get('name', '?')!r}: <{bad}> inside a model is not supported")
    mpose = _pose(model, "model")
    shapes = []
    for li, link in enumerate(model.findall("link")):
        lname = link.get("name", f"link_{li}")
        lpose = _pose(link, f"link {lname!r}")
        for tag, collision in (("collision", True), ("visual", False)):
            for ei, el in enumerate(link.findall(tag)):
                ename = el.get("name", f"{tag}_{ei}")
                where = f"link {lname!r} {tag} {ename!r}"
                p = pose_compose(lpose, _pose(el, where))
                shapes.append(_shape(el, where, ename, p, collision))
    return SdfModel(name=model.get("name", ""), pose=mpose, static=_bool(model.findtext("static", "false")),
                    shapes=tuple(shapes))


def _numbers(text, where, n=None):
    try:
        vals = [float(t) for t in text.split()]
    except ValueError:
        raise SimError(f"{where}: expected numbers, got {text.strip()!r}") from None
    if n is not None and len(vals) != n:
        raise SimError(f"{where}: expected {n} numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise SimError(f"{where}: numbers must be finite, got {text.strip()!r}")
    return vals


def _pose(el, where):
    p = el.find("pose")
    if p is None or not (p.text or "").strip():
        return _ORIGIN
    vals = _numbers(p.text, f"{where} <pose>")
    if len(vals) == 6:
        return tuple(vals[0:3]) + quat_from_rpy(*vals[3:6])
    if len(vals) == 7 and p.get("rotation_format") == "quat_xyzw":
        return tuple(vals[0:3]) + normalize_quat(tuple(vals[3:7]))
    raise SimError(f"{where} <pose>: expected 'x y z roll pitch yaw', got {p.text.strip()!r}")


def _bool(text):
    return text.strip().lower() in ("1", "true")


def _positive(el, tag, where):
    t = el.findtext(tag)
    if t is None:
        raise SimError(f"{where}: <{tag}> missing")
    v = _numbers(t, f"{where} <{tag}>", 1)[0]
    if v <= 0:
        raise SimError(f"{where} <{tag}>: must be > 0, got {v}")
    return v


def _shape(el, where, name, pose, collision):
    geom = el.find("geometry")
    if geom is None or len(geom) == 0:
        raise SimError(f"{where}: <geometry> missing or empty")
    g = geom[0]
    kind = g.tag
    kw = {}
    if kind == "box":
        size = _numbers(g.findtext("size", ""), f"{where} box <size>", 3)
        if min(size) <= 0:
            raise SimError(f"{where} box <size>: every side must be > 0, got {size}")
        kw["size"] = tuple(size)
    elif kind == "cylinder":
        kw["radius"] = _positive(g, "radius", f"{where} cylinder")
        kw["length"] = _positive(g, "length", f"{where} cylinder")
    elif kind == "sphere":
        kw["radius"] = _positive(g, "radius", f"{where} sphere")
    else:
        raise SimError(f"{where}: unknown geometry <{kind}> (supported: box, cylinder, sphere)")
    color = DEFAULT_COLOR
    if not collision:
        mat = el.find("material")
        if mat is not None:
            for tag in ("diffuse", "ambient"):
                t = mat.findtext(tag)
                if t:
                    try:
                        c = _numbers(t, f"{where} <{tag}>")
                        if len(c) in (3, 4):
                            color = tuple(min(1.0, max(0.0, x)) for x in c) + ((1.0,) if len(c) == 3 else ())
                            break
                    except SimError:
                        pass  # a colour only matters for the viewer
    return Shape(kind, name, pos=pose[0:3], quat=pose[3:7], collision=collision, visual=not collision, color=color,
                 **kw)
