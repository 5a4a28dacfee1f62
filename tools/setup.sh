#!/usr/bin/env bash
# One-command setup: Debian packages (tools/apt-packages.txt), the venv (.venv), pinned PyPI packages.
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
.venv/bin/python -c "import rospy, torch, pybullet, PyQt5, pyqtgraph, rosbags" >/dev/null 2>&1 \
  || fail "import check" "the venv cannot import its packages; delete .venv and run make setup again"
