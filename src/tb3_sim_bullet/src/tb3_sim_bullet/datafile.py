"""Reading the package's YAML data files (worlds, robots): every error names the file and the field.

`read_yaml(path, error)` loads a file; `Reader` checks its fields. Both raise `error` (WorldError, RobotError) with
messages of the form ``my.yaml: models[1].shapes[0].radius: must be a number > 0, got -1``.
"""
import math
import os

import yaml


def read_yaml(path, error, kind):
    """The parsed YAML of `path`; `kind` ("world file", "robot file") is used in the messages."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise error(f"{path}: cannot read {kind}: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise error(f"{path}: not a UTF-8 text file (byte {e.start}); a {kind} is YAML") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise error(f"{os.path.basename(path)}: not valid YAML: {e}") from None


class Reader:
    """Field checks for one file; subclasses set `error` (the exception class)."""
    error = ValueError

    def __init__(self, fname, path):
        self.fname = fname
        self.path = path

    def fail(self, field, msg):
        raise self.error(f"{self.fname}: {field}: {msg}")

    def mapping(self, node, field, required=(), optional=()):
        if not isinstance(node, dict):
            self.fail(field, f"must be a mapping, got {type(node).__name__}")
        for k in required:
            if k not in node:
                self.fail(f"{field}.{k}" if field else k, "missing")
        unknown = sorted(set(node) - set(required) - set(optional), key=str)
        if unknown:
            self.fail(f"{field}.{unknown[0]}" if field else str(unknown[0]),
                      f"unknown field (allowed: {', '.join(sorted(set(required) | set(optional)))})")
        return node

    def number(self, node, key, field, default=None, positive=False, nonneg=False):
        f = f"{field}.{key}" if field else key
        if key not in node:
            if default is None:
                self.fail(f, "missing")
            return float(default)
        v = node[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(f, f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            self.fail(f, f"must be a number > 0, got {v!r}")
        if nonneg and v < 0:
            self.fail(f, f"must be a number >= 0, got {v!r}")
        return float(v)

    def integer(self, node, key, field, default=None, minimum=None):
        f = f"{field}.{key}" if field else key
        if key not in node:
            if default is None:
                self.fail(f, "missing")
            return int(default)
        v = node[key]
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(f, f"must be an integer, got {v!r}")
        if minimum is not None and v < minimum:
            self.fail(f, f"must be an integer >= {minimum}, got {v!r}")
        return v

    def vector(self, node, key, field, n, default=None, positive=False):
        f = f"{field}.{key}"
        if key not in node:
            if default is None:
                self.fail(f, "missing")
            return tuple(default)
        v = node[key]
        if not isinstance(v, (list, tuple)) or len(v) != n:
            self.fail(f, f"must be a list of {n} numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                self.fail(f"{f}[{i}]", f"must be a finite number, got {x!r}")
            if positive and x <= 0:
                self.fail(f"{f}[{i}]", f"must be a number > 0, got {x!r}")
            out.append(float(x))
        return tuple(out)

    def name(self, node, key, field, default=None):
        f = f"{field}.{key}" if field else key
        v = node.get(key, default)
        if v is None:
            self.fail(f, "missing")
        if not isinstance(v, str) or not v.strip():
            self.fail(f, f"must be a non-empty string, got {v!r}")
        return v

    def boolean(self, node, key, field, default):
        v = node.get(key, default)
        if not isinstance(v, bool):
            self.fail(f"{field}.{key}", f"must be true or false, got {v!r}")
        return v

    def yaw(self, node, field):
        if "yaw" in node and "yaw_deg" in node:
            self.fail(f"{field}.yaw", "give yaw (rad) or yaw_deg, not both")
        if "yaw_deg" in node:
            return math.radians(self.number(node, "yaw_deg", field))
        return self.number(node, "yaw", field, default=0.0)
