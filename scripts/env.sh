# Environment for running the package off-screen; sourced by the Makefile targets.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/cograsp-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
