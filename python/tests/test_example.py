"""The closed-loop example runs, and the adaptive law cancels the wind the thesis's law
cannot (measured, not assumed: both numbers come from the same simulator)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import closed_loop  # noqa: E402


def test_adaptive_law_cancels_an_unknown_wind() -> None:
    thesis, _ = closed_loop.run(adaptive=False, duration=20.0)
    adaptive, estimate_error = closed_loop.run(adaptive=True, duration=20.0)
    assert thesis > 0.05  # 0.3 N on 0.3 kg: the thesis's law settles centimetres off
    assert adaptive < 1e-3 and estimate_error < 1e-2
