"""Per-call cost of slung's load controller from Python, against the `slung eval` pipe, in one
run on the same request (medians of repeated batches; ratios are what to compare, absolute
times depend on the machine):

    python benches/overhead.py [--slung PATH/TO/slung]   # default: ../target/release/slung

- native: the same `control` timed inside Rust (what the chain itself costs);
- typed: `LoadController.control(p_l, v_l, r_l, omega_l, reference)` with NumPy arrays, the
  whole chain evaluated (every output, the Lyapunov identity terms included), and the command's
  τ read back as an array;
- flight: `LoadQuadrotorController.command("rates", …)`, the rates command group only;
- evaluate: `slung.evaluate(request, no_echo=True)`, the dict through JSON as one `slung eval`
  line (json.dumps, the Rust answer, json.loads);
- pipe: the same request written to `slung eval --no-echo` and its answer read back and parsed,
  in lock step (json.dumps, a write, a read, json.loads).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path
from typing import Callable, Dict, List

import numpy as np

import slung

STATE = dict(
    p_l=np.array([0.1, -0.2, 0.3]), v_l=np.array([0.05, 0.0, -0.1]),
    r_l=np.array([0.0, 0.6, 0.8]), omega_l=np.array([0.2, 0.0, 0.0]),
)
PARAMS = dict(g=9.81, m=1.0, m_l=0.3, rope_length=1.2, k_r=2.0, w_r=1.5, k_w=3.0, w_w=0.8)


def per_call(f: Callable[[], object], batch: int, batches: int = 15) -> float:
    """Median seconds per call over `batches` batches of `batch` calls."""
    times: List[float] = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(batch):
            f()
        times.append((time.perf_counter() - t0) / batch)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default = Path(__file__).resolve().parents[2] / "target" / "release" / "slung"
    ap.add_argument("--slung", type=Path, default=default, help="the slung binary for the pipe")
    args = ap.parse_args()

    law = slung.Bounded(k=1.0, shaping="c3")
    ctrl = slung.LoadController(**PARAMS, law=law)
    ref = np.zeros((ctrl.JET_LEN, 3))
    quad = slung.LoadQuadrotorController(
        **PARAMS, k_b=4.0, w_b=2.0, k_omega=6.0, w_omega=0.5, inertia=[0.02, 0.02, 0.04],
        law=slung.Bounded(k=1.0, shaping="c5"),
    )
    quad_ref = np.zeros((quad.JET_LEN, 3))
    R = np.eye(3)
    request: Dict[str, object] = {
        "system": "load", "law": "bounded", "shaping": "c3",
        "params": {"g": 9.81, "m": 1.0, "m_l": 0.3, "L": 1.2, "k_r": 2.0, "w_r": 1.5, "k_w": 3.0,
                   "w_w": 0.8, "k": 1.0},
        "state": {k: v.tolist() for k, v in STATE.items()},
        "reference": ref.tolist(),
    }
    s = list(STATE.values())
    results = {
        "native": statistics.median(ctrl._seconds_per_call(*s, ref, 20000) for _ in range(15)),
        "typed": per_call(lambda: ctrl.control(*s, ref).tau, 20000),
        "flight": per_call(lambda: quad.command("rates", *s, R, np.zeros(3), quad_ref).vector, 20000),
        "evaluate": per_call(lambda: slung.evaluate(request, no_echo=True), 2000),
    }
    # The same answer both ways, or the comparison means nothing.
    expected = ctrl.control(*s, ref).tau
    assert np.allclose(slung.evaluate(request)["outputs"]["tau"], expected, rtol=1e-14)

    if args.slung.exists():
        with subprocess.Popen(
            [str(args.slung), "eval", "--no-echo", "-"], stdin=subprocess.PIPE, stdout=subprocess.PIPE
        ) as pipe:
            assert pipe.stdin is not None and pipe.stdout is not None
            stdin, stdout = pipe.stdin, pipe.stdout

            def round_trip() -> object:
                # What a client of the pipe does per step: the request out, the answer in.
                stdin.write((json.dumps(request) + "\n").encode())
                stdin.flush()
                return json.loads(stdout.readline())

            answer = round_trip()
            assert isinstance(answer, dict)
            assert np.allclose(answer["outputs"]["tau"], expected, rtol=1e-14)
            results["pipe"] = per_call(round_trip, 500)
            stdin.close()
    else:
        print(f"(no {args.slung}: `cargo build --release` for the pipe's figure)")

    for name, t in results.items():
        ratio = f"  ({t / results['typed']:.1f}× typed)" if name not in ("typed", "native") else ""
        print(f"{name:9s} {t * 1e6:9.3f} µs per call{ratio}")
    overhead = results["typed"] - results["native"]
    print(f"the binding's own cost per typed call: {overhead * 1e6:.3f} µs")


if __name__ == "__main__":
    main()
