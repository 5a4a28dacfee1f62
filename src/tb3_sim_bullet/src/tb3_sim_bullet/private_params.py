"""A node's private params that it does not know (`_bogus:=1`, a typo such as `_max_step:=5`): an error naming them,
the known ones and, where it looks like a typo, the nearest known name. No rospy: the nodes pass the parameter
server's names (rospy.get_param_names()) and their own name."""
from __future__ import annotations

import difflib


def private_names(all_names, node_name: str) -> list[str]:
    """The private params set under `node_name` (`/gazebo`): the first name below it (`/gazebo/a/b` -> `a`)."""
    prefix = node_name.rstrip("/") + "/"
    return sorted({n[len(prefix):].split("/")[0] for n in all_names if n.startswith(prefix) and len(n) > len(prefix)})


def unknown_params_message(given, known, also_set=()) -> str | None:
    """One line naming every name of `given` not in `known` (with `did you mean` for a close one), or None.
    `also_set`: names the node sets itself, which are no unknown params but are not offered as known ones."""
    known = sorted(set(known))
    unknown = [n for n in given if n not in known and n not in also_set]
    if not unknown:
        return None
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=1)
        parts.append(f"_{name}:=" + (f" (did you mean _{close[0]}:=?)" if close else ""))
    return (f"unknown private param{'s' if len(unknown) > 1 else ''} {', '.join(parts)}; the known ones are "
            f"{', '.join('_' + k for k in known)}")
