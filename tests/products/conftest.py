"""The products tests share the constructed node series of tests/analysis/series_truth.py."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "analysis"))
