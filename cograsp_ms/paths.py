"""Where the package's shipped files live (works for editable and regular installs)."""

from pathlib import Path

import cograsp_ms.assets as _assets

ASSET_DIR = Path(_assets.__file__).resolve().parent
ROBOT_URDF = ASSET_DIR / "robots" / "dingo_gen3lite" / "dingo_gen3lite.urdf"
