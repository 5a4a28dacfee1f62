"""Where the package's data files live (worlds/, robots/, urdf/, models/), in the source tree or an install space."""
import os
from pathlib import Path

_HERE = os.path.dirname(os.path.abspath(__file__))


def package_dir():
    """The tb3_sim_bullet package directory (the one holding package.xml, worlds/ and models/)."""
    src = os.path.normpath(os.path.join(_HERE, "..", ".."))
    if os.path.isfile(os.path.join(src, "package.xml")):
        return src
    try:  # installed: data is under share/tb3_sim_bullet
        import rospkg  # local: only an install space needs ROS's rospkg; every module imports paths without ROS
        return rospkg.RosPack().get_path("tb3_sim_bullet")
    except Exception as e:  # pragma: no cover - only without a source tree
        raise FileNotFoundError(f"cannot find the tb3_sim_bullet package directory (looked in {src}): {e}") from e


def worlds_dir():
    return os.path.join(package_dir(), "worlds")


def world_file(name):
    return os.path.join(worlds_dir(), name + ".yaml")


def world_names():
    return sorted(f[:-5] for f in os.listdir(worlds_dir()) if f.endswith(".yaml"))


def robots_dir():
    return os.path.join(package_dir(), "robots")


def robot_file(name):
    return os.path.join(robots_dir(), name + ".yaml")


def robot_names():
    return sorted(f[:-5] for f in os.listdir(robots_dir()) if f.endswith(".yaml"))


def urdf_file(file_name):
    """A URDF in urdf/ (a robot file's `urdf` field)."""
    return os.path.join(package_dir(), "urdf", file_name)


def goal_box_sdf():
    """Path of the goal marker SDF (the reference's turtlebot3_square/goal_box/model.sdf)."""
    return os.path.join(package_dir(), "models", "goal_box", "model.sdf")


def read_goal_box_sdf():
    with open(goal_box_sdf(), encoding="utf-8") as f:
        return f.read()


# The workspace (the checkout's root, the catkin workspace): src/tb3_sim_bullet/src/tb3_sim_bullet/paths.py -> root.
# Files named in presets, specs and records (goals files, run folders) are relative to it.
WORKSPACE = Path(__file__).resolve().parents[4]


def workspace_path(name) -> Path:
    """A path named relative to the workspace (goals.test_file, a spec's out, ...); an absolute one as is."""
    path = Path(name).expanduser()
    return path if path.is_absolute() else WORKSPACE / path
