#!/usr/bin/env bash
# Make SAPIEN able to render off-screen. Called by setup.sh with the venv's python.
# Does nothing where SAPIEN already finds a rendering device (a working GPU driver
# or a new-enough Mesa); otherwise installs Mesa's lavapipe >= 24.3 (SETUP_NOTES:
# Debian 12 needs bookworm-backports, Debian 13 ships it).
set -euo pipefail
PY="$1"

can_render() {
  "$PY" - <<'PYEOF' >/dev/null 2>&1
import sapien, sapien.render
sapien.render.RenderSystem()
PYEOF
}

if can_render; then
  exit 0
fi

if [ ! -r /etc/os-release ]; then
  echo "setup: SAPIEN cannot render and this is not a Debian machine; install a Vulkan driver (Mesa lavapipe >= 24.3)" >&2
  exit 2
fi
. /etc/os-release
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

case "${VERSION_CODENAME:-}" in
  bookworm)
    src=/etc/apt/sources.list.d/cograsp-bookworm-backports.sources
    if [ ! -f "$src" ]; then
      # Same URIs and keyring as the machine's own bookworm entry.
      uris=$(awk '/^URIs:/{u=$2} /^Suites:/{ if ($0 ~ /(^| )bookworm( |$)/) {print u; exit} }' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
      key=$(awk '/^Signed-By:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
      uris=${uris:-http://deb.debian.org/debian}
      key=${key:-/usr/share/keyrings/debian-archive-keyring.gpg}
      printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: %s\n' "$uris" "$key" | $SUDO tee "$src" >/dev/null
    fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers libvulkan1 >/dev/null
    ;;
  *)
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
    ;;
esac

if ! can_render; then
  echo "setup: installed Mesa's Vulkan driver but SAPIEN still finds no rendering device" >&2
  exit 2
fi
