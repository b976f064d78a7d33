#!/usr/bin/env bash
# Idempotent set-up of a fresh checkout: virtual environment in .venv with the pinned
# packages (torch/torchvision as SETUP_NOTES says), the package itself (editable), and
# off-screen Vulkan rendering where the machine cannot render yet.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi

stamp=.venv/.cograsp-installed
want=$(cat pyproject.toml | sha1sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "setup: installing pinned packages into .venv (first run takes a few minutes)" >&2
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -e ".[test]" 2>&1 \
    | grep -v "is ignored: it is neither a file nor a directory" >&2 || true
  .venv/bin/python -c "import cograsp_ms, mani_skill, torch, toppra" \
    || { echo "setup: package installation failed" >&2; exit 1; }
  echo "$want" > "$stamp"
fi

bash scripts/ensure_vulkan.sh .venv/bin/python
