"""What Gazebo's /gazebo/get_model_properties reports of a model, for the simulator's models (no ROS).

Gazebo lists a model's links (`body_names`), their collisions (`geom_names`), its joints and whether it is static.
Here a world or spawned model is one rigid body, `link`, whose collisions are its collision shapes (named as in the
world file or the SDF). The robot's links and joints come from its URDF as Gazebo makes a model of it: a link fixed
to its parent is merged into it, so the Burger is base_footprint and the two wheel links, with the two wheel joints;
its collisions are the simulator's collision shapes of the robot file.
"""
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from . import paths

BODY = "link"  # the one body of a world or spawned model


@dataclass(frozen=True)
class ModelProperties:
    is_static: bool
    body_names: tuple
    geom_names: tuple
    joint_names: tuple


def urdf_bodies_and_joints(urdf_path):
    """(bodies, joints) of a URDF as a Gazebo model: the links not fixed to a parent, the joints that move."""
    root = ET.parse(urdf_path).getroot()
    fixed_children = {j.find("child").get("link") for j in root.iter("joint")
                      if j.get("type") == "fixed" and j.find("child") is not None}
    bodies = tuple(link.get("name") for link in root.iter("link") if link.get("name") not in fixed_children)
    joints = tuple(j.get("name") for j in root.iter("joint") if j.get("type") != "fixed")
    return bodies, joints


def robot_properties(robot_model):
    bodies, joints = urdf_bodies_and_joints(paths.urdf_file(robot_model.urdf)) if robot_model.urdf else ((), ())
    return ModelProperties(False, bodies, tuple(s.name for s in robot_model.shapes if s.collision), joints)


def model_properties(spec):
    """Of a world or spawned model (a shapes.ModelSpec)."""
    return ModelProperties(bool(spec.static), (BODY,), tuple(s.name for s in spec.shapes if s.collision), ())
