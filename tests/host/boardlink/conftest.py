"""Lets the board-link tests import their fake board (``fake_board``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
