"""Shared by every test folder: tests/support (helpers imported by name, e.g. child_signals,
kitti_calib) is put on the import path."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "support"))
