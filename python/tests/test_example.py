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


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_waypoints_example(png: Path, hide_matplotlib: bool) -> str:
    """examples/waypoints.py as a script, optionally with matplotlib made unimportable."""
    import subprocess

    hide = "sys.modules['matplotlib'] = None; " if hide_matplotlib else ""
    code = (
        f"import runpy, sys; {hide}sys.argv = ['waypoints.py', '--png', {str(png)!r}]; "
        f"runpy.run_path({str(EXAMPLES / 'waypoints.py')!r}, run_name='__main__')"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_waypoints_example_flies_through_its_waypoints(tmp_path: Path) -> None:
    sys.path.insert(0, str(EXAMPLES))
    import waypoints

    worst = waypoints.main(["--png", str(tmp_path / "w.png")])
    # Measured from the run: the load passes each of the six waypoints within 1 mm (0.1 mm).
    assert 0 < worst < 1e-3 and len(waypoints.WAYPOINTS) >= 5
    has_matplotlib = (tmp_path / "w.png").exists()
    # As a script, with the plot when matplotlib is importable and without it otherwise.
    out = run_waypoints_example(tmp_path / "script.png", hide_matplotlib=False)
    assert out.count("waypoint at t =") == 6 and "worst miss at the waypoints" in out
    assert (tmp_path / "script.png").exists() == has_matplotlib == ("plot:" in out)
    out = run_waypoints_example(tmp_path / "hidden.png", hide_matplotlib=True)
    assert "matplotlib is not installed: no plot" in out and not (tmp_path / "hidden.png").exists()
