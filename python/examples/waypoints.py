"""A flight through waypoints with `slung.simulate`: the load below an ordinary quadrotor.

The vehicle of configs/sim_load_quadrotor.toml (0.75 kg, a 0.15 kg load on 1 m of rope, four
rotors of 0–10 N, body rates at 250 Hz) carries the load through six waypoints in 3-D, from the
first, at rest; the reference is the smoothest path through them that slung builds (p* … p*⁽⁶⁾
continuous at every waypoint). The simulation is `slung sim`'s, in the same Rust code, returned
as NumPy arrays. Run it:

    python examples/waypoints.py [--png out/waypoints.png]

and it prints how far the load was from each waypoint when it was due there, the worst of
them, and, when matplotlib is installed, plots the load's path (top view and height, the
waypoints marked) to the PNG.
"""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

import slung

# Rows [t, x, y, z] (s, m).
WAYPOINTS = [
    [0.0, 0.0, 0.0, 1.5],
    [6.0, 1.5, 0.0, 2.0],
    [12.0, 1.5, 1.5, 2.5],
    [18.0, 0.0, 1.5, 2.0],
    [24.0, 0.0, 0.0, 1.5],
    [30.0, 0.75, 0.75, 2.0],
]


def experiment(duration: float = 36.0) -> slung.Experiment:
    """The flight, with the keys of a `slung sim` TOML file."""
    return slung.Experiment(
        system="load_quadrotor",
        scenario="waypoints",
        duration=duration,
        physical={"m": 0.75, "m_l": 0.15, "L": 1.0},
        controller={"shaping": "c5", "interface": "rates"},
        attitude={"inertia": [0.0053, 0.0049, 0.0098]},
        rotors={"max_force": 10.0},
        trajectory={"waypoints": WAYPOINTS},
        sim={"control_rate": 250.0, "substeps": 4, "record_rate": 50.0},
    )


def misses(sim: slung.Simulation) -> List[Tuple[float, float]]:
    """(t, ‖p_l(t) − waypoint‖) at every waypoint's time within the run (m)."""
    ch = sim.channels
    t = ch["t"]
    p_l = np.column_stack([ch["p_l_x"], ch["p_l_y"], ch["p_l_z"]])
    out = []
    for tw, *point in WAYPOINTS:
        if tw > t[-1]:
            break
        i = int(np.argmin(np.abs(t - tw)))  # the waypoints' times are recorded samples
        out.append((tw, float(np.linalg.norm(p_l[i] - np.array(point)))))
    return out


def pyplot() -> Optional[Any]:
    """matplotlib.pyplot on a file backend, or None where matplotlib is not installed."""
    try:
        matplotlib = importlib.import_module("matplotlib")
    except ImportError:
        return None
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


def plot(sim: slung.Simulation, png: Path) -> bool:
    """The load's path and the reference from above and over time, waypoints marked; False
    (nothing written) without matplotlib."""
    plt = pyplot()
    if plt is None:
        return False
    ch = sim.channels
    w = np.array(WAYPOINTS)
    fig, (top, height) = plt.subplots(1, 2, figsize=(12, 5))
    top.plot(ch["p_l_x"], ch["p_l_y"], lw=3, alpha=0.6, label="load p_l")
    top.plot(ch["ref_x"], ch["ref_y"], "--", color="k", lw=1, label="reference p*")
    top.plot(w[:, 1], w[:, 2], "o", color="C3", label="waypoints")
    top.set(xlabel="x (m)", ylabel="y (m)", title="top view", aspect="equal")
    top.legend()
    height.plot(ch["t"], ch["p_l_z"], lw=3, alpha=0.6, label="load p_l")
    height.plot(ch["t"], ch["ref_z"], "--", color="k", lw=1, label="reference p*")
    height.plot(w[:, 0], w[:, 3], "o", color="C3", label="waypoints")
    height.set(xlabel="t (s)", ylabel="z (m)", title="height")
    height.legend()
    fig.suptitle("load_quadrotor through six waypoints (slung.simulate)")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return True


def main(argv: Optional[Sequence[str]] = None) -> float:
    ap = argparse.ArgumentParser(description="A flight through waypoints with slung.simulate.")
    ap.add_argument("--png", type=Path, default=Path("out") / "waypoints.png")
    ap.add_argument("--duration", type=float, default=36.0, help="simulated seconds")
    args = ap.parse_args(argv)
    sim = slung.simulate(experiment(args.duration))
    if sim.ended_early:
        raise SystemExit(f"the flight ended early: {sim.errors}")
    found = misses(sim)
    for t, miss in found:
        print(f"waypoint at t = {t:4.1f} s: the load {miss * 1000:7.3f} mm from it")
    worst = max(m for _, m in found)
    print(f"worst miss at the waypoints: {worst * 1000:.3f} mm "
          f"(final error {sim.summary['final_position_error_m'] * 1000:.3f} mm)")
    if plot(sim, args.png):
        print(f"plot: {args.png}")
    else:
        print("matplotlib is not installed: no plot (pip install matplotlib for one)")
    return worst


if __name__ == "__main__":
    main()
