"""The workspace's layering, checked from the code's own imports (ast; nothing is imported or run).

    python tools/layers.py            # modules per folder, and every import that runs against the layering

Packages depend one way: tb3_sim_bullet <- turtlebot3_dqn <- tb3_eval_gui <- tb3_studies. Inside turtlebot3_dqn the
layers are guard <- tasks <- envs <- learning <- runs <- ros <- the entry points at the package's top (the CLIs and
the reference import paths). A module may import its own layer and the ones below it, never one above.
ROS modules (rospy, message packages) are only `envs.ros_backend`, `envs.goal_marker`, `ros.*` and the reference
shims; every other module imports without rospy (tests/test_layers.py checks both).
"""
from __future__ import annotations

import argparse
import ast
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["tb3_sim_bullet", "turtlebot3_dqn", "tb3_eval_gui", "tb3_studies"]
DQN_LAYERS = ["guard", "tasks", "envs", "learning", "runs", "ros"]  # then the top-level entry points
ROS_IMPORTS = {"rospy", "rosgraph", "rosbag", "gazebo_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs",
               "std_msgs", "std_srvs", "visualization_msgs", "tf2_msgs", "rosgraph_msgs", "tf"}
ROS_MODULES_DQN = {"envs.ros_backend", "envs.goal_marker", "environment", "environment_stage_1",
                   "environment_stage_2", "environment_stage_3", "environment_stage_4", "respawnGoal"}


def modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the four packages."""
    out = {}
    for pkg in PACKAGES:
        base = ROOT / "src" / pkg / "src"
        for f in sorted((base / pkg).rglob("*.py")):
            parts = list(f.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def imports_of(path: Path, name: str) -> list[tuple[int, str]]:
    """(line, imported dotted module) for every import in a file, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.append((node.lineno, mod))
            found += [(node.lineno, f"{mod}.{a.name}") for a in node.names]  # `from pkg import module`
    return found


def rank(module: str) -> tuple[int, int] | None:
    """(package rank, layer rank inside turtlebot3_dqn); None for modules outside the workspace."""
    top = module.split(".")[0]
    if top not in PACKAGES:
        return None
    inner = 0
    if top == "turtlebot3_dqn":
        parts = module.split(".")
        if len(parts) == 1:
            inner = 0
        elif parts[1] in DQN_LAYERS:
            inner = DQN_LAYERS.index(parts[1])
        else:
            inner = len(DQN_LAYERS)  # an entry point
    return PACKAGES.index(top), inner


def violations(mods: dict[str, Path] | None = None) -> list[str]:
    mods = mods or modules()
    bad = []
    for name, path in mods.items():
        mine = rank(name)
        for line, imp in imports_of(path, name):
            if imp not in mods:
                continue
            theirs = rank(imp)
            if theirs is not None and mine is not None and theirs > mine:
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} imports {imp}, a layer above it")
    return sorted(set(bad))


def ros_modules(mods: dict[str, Path] | None = None) -> set[str]:
    """The modules allowed to import rospy and ROS messages."""
    mods = mods or modules()
    allowed = {f"turtlebot3_dqn.{m}" for m in ROS_MODULES_DQN}
    allowed |= {m for m in mods if m.startswith("turtlebot3_dqn.ros.")}
    allowed |= {"tb3_sim_bullet.ros_bridge", "tb3_sim_bullet.ros_extras"}
    return allowed


def ros_leaks(mods: dict[str, Path] | None = None) -> list[str]:
    mods = mods or modules()
    allowed = ros_modules(mods)
    bad = []
    for name, path in mods.items():
        if name in allowed:
            continue
        for line, imp in imports_of(path, name):
            if imp.split(".")[0] in ROS_IMPORTS:
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} imports {imp} (not a ROS module)")
    return sorted(set(bad))


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args(argv)
    mods = modules()
    folders = Counter(str(p.parent.relative_to(ROOT)) for p in mods.values() if p.name != "__init__.py")
    print("modules per folder:")
    for folder, n in sorted(folders.items()):
        print(f"  {n:3d}  {folder}")
    bad = violations(mods)
    leaks = ros_leaks(mods)
    print(f"imports against the layering: {len(bad)}")
    for b in bad:
        print("  " + b)
    print(f"ROS imports outside the ROS modules: {len(leaks)}")
    for b in leaks:
        print("  " + b)
    return 1 if bad or leaks else 0


if __name__ == "__main__":
    sys.exit(main())
