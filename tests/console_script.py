"""Where the ``millvib`` console script is: beside the interpreter running the tests (the
venv's ``bin``, also when the venv is not activated, as in ``.venv/bin/python -m pytest``),
else on PATH; None when it is not installed."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

_BESIDE = Path(sys.executable).with_name("millvib")
MILLVIB: str | None = str(_BESIDE) if _BESIDE.exists() else shutil.which("millvib")
