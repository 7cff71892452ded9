#!/usr/bin/env bash
# Set up everything ablate needs on a fresh machine, idempotently:
# a virtual environment in .venv with torch 2.13.0 (CPU) installed FIRST, so that no
# later step can pull another torch build, then ablate with its dev and ray extras and the
# foreign trainers' extras (hydra, wandb, rl_zoo3), every install constrained by
# scripts/constraints.txt; mjlab in its own venv .venv-mjlab (it pins mujoco 3.x, ablate 4.x);
# as root, Debian's libosmesa6 (offscreen MuJoCo) and chromium (the HTML report test).
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
if ! .venv/bin/python -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '2.13.0')" 2>/dev/null; then
  .venv/bin/python -m pip install -q torch==2.13.0
fi
.venv/bin/python -m pip install -q -e ".[dev,ray]" -c scripts/constraints.txt
# The foreign trainers the tests run for real (docs/trainers/), with torch pinned: a
# trainer's dependency must never pull another torch build.
.venv/bin/python -m pip install -q -e ".[hydra,wandb,rl_zoo3]" -c scripts/constraints.txt

# mjlab (the `mjlab` extra's pin, read from pyproject.toml) needs mujoco 3.x: its own venv,
# torch 2.13.0 first there too, so that rsl-rl-lib's unpinned torchvision cannot pull a
# CUDA torch. The tests call .venv-mjlab/bin/train; ablate itself is not installed there.
MJLAB_REQ=$(.venv/bin/python -c "import tomllib; print(tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['mjlab'][0])")
if [ ! -x .venv-mjlab/bin/python ]; then
  "$PY" -m venv .venv-mjlab
fi
if ! .venv-mjlab/bin/python -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '2.13.0')" 2>/dev/null; then
  .venv-mjlab/bin/python -m pip install -q torch==2.13.0
fi
.venv-mjlab/bin/python -m pip install -q "$MJLAB_REQ" -c scripts/constraints.txt
for venv in .venv .venv-mjlab; do
  "$venv/bin/python" -c "import torch, sys; v = torch.__version__; print('$venv: torch', v); sys.exit(not v.startswith('2.13.0'))"
done

# OSMesa gives MuJoCo an offscreen GL context on machines without a GPU (ablate eval --render).
if ! ldconfig -p 2>/dev/null | grep -q libOSMesa; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    (apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null) || echo "bootstrap: libosmesa6 not installed; render tests will skip" >&2
  else
    echo "bootstrap: libosmesa6 missing and not root; render tests will skip" >&2
  fi
fi

# Debian's chromium opens report.html headless in the report test (never a browser build
# that downloads itself: these machines cannot fetch one). Without it that test skips.
if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    (apt-get update -qq && apt-get install -y -qq chromium >/dev/null) || echo "bootstrap: chromium not installed; the browser test will skip" >&2
  else
    echo "bootstrap: chromium missing and not root; the browser test will skip" >&2
  fi
fi
