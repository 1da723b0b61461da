"""Where the project's files are: the one place that finds the repository and the shared data.

The package lives in the repository (an editable install), so the repository is this file's
parent's parent; the real data of ../shared/data sits beside the repository unless
$GAME_SHARED_DATA points elsewhere. Imports nothing from the package.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
RTL = REPO / "rtl"
TB = REPO / "tb"
DOCS = REPO / "docs"


def shared_data_dir() -> Path | None:
    """``$GAME_SHARED_DATA``, else ``../shared/data`` beside the repository, if it exists."""
    env = os.environ.get("GAME_SHARED_DATA")
    cand = Path(env) if env else REPO.parent / "shared" / "data"
    return cand if cand.is_dir() else None
