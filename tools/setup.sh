#!/usr/bin/env bash
# One-command setup: Debian packages (tools/apt-packages.txt), the venv (.venv), pinned PyPI packages, and the
# workspace's packages on the venv's path (a .pth).
# Idempotent and a fast no-op when everything is there. Each step says what failed and what to do.
set -euo pipefail
cd "$(dirname "$0")/.."

fail() { echo "make setup: FAILED at step '$1': $2" >&2; exit 1; }

# 1. Debian packages
mapfile -t pkgs < <(grep -v '^\s*#' tools/apt-packages.txt | sed 's/\s.*//' | grep -v '^$')
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "make setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  [ "$(id -u)" = 0 ] || SUDO=sudo
  ${SUDO:-} apt-get update -q || fail "apt-get update" "cannot reach Debian's package mirrors; check the network, or install by hand: ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive ${SUDO:-} apt-get install -y -q "${missing[@]}" \
    || fail "apt-get install" "could not install: ${missing[*]} (is the Debian mirror reachable?)"
fi

# 2. The virtual environment (system site packages, so Debian's rospy is importable)
if [ ! -x .venv/bin/python ]; then
  echo "make setup: creating .venv"
  /usr/bin/python3 -m venv --system-site-packages .venv || fail "venv" "install python3-venv (apt-get install python3-venv)"
fi
touch .venv/CATKIN_IGNORE

# 3. Pinned PyPI packages (re-run only when requirements.txt changes)
stamp=.venv/.requirements.sha256
want=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "make setup: pip install -r requirements.txt"
  .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt \
    || fail "pip install" "cannot install requirements.txt from PyPI; check the network (torch must be pinned to 2.13.0, the CPU build)"
  echo "$want" > "$stamp"
fi
.venv/bin/python -c "import rospy, torch, pybullet, PyQt5, pyqtgraph, rosbags, gymnasium, stable_baselines3" >/dev/null 2>&1 \
  || fail "import check" "the venv cannot import its packages; delete .venv and run make setup again"

# 4. The workspace's own packages (src/*/src) on the venv's sys.path, so that `.venv/bin/python bench/x.py`, tools/
#    and pytest import them without `source devel/setup.bash` (sourced, PYTHONPATH comes first: the same sources).
#    The .pth finds the checkout from sys.prefix (<checkout>/.venv), so a .venv shared by several checkouts
#    through a symlink gives each checkout its own sources.
pth="$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')/tb3_workspace.pth"
# (one line: site.py runs a .pth's `import` lines, here once per visit of site-packages, hence `not in sys.path`)
want_pth='import os, sys, glob; sys.path.extend(p for p in sorted(glob.glob(os.path.join(os.path.dirname(sys.prefix), "src", "*", "src"))) if p not in sys.path)'
if [ "$(cat "$pth" 2>/dev/null)" != "$want_pth" ]; then
  printf '%s\n' "$want_pth" > "$pth" || fail "workspace .pth" "cannot write $pth"
fi
here=$(pwd -P)
(cd / && env -u PYTHONPATH TB3_CHECKOUT="$here" "$here/.venv/bin/python" -c \
  'import os, sys, tb3_sim_bullet.harness as h; sys.exit(str(h.WORKSPACE) != os.environ["TB3_CHECKOUT"])') \
  || fail "workspace .pth" "$here/.venv/bin/python does not import this checkout's src/*/src packages (see $pth)"
