"""Per-call time of the QP baseline's compiled solver against quadprog, on QPs of the law's shape.

The QP of :mod:`avsc.control.qp_damper`: ``n`` joint accelerations (3: the paper's planar arm;
7: a Panda), Hessian ``J^T J + w I`` with a random task Jacobian ``J`` (2 or 6 rows), ``4 n``
bound rows and ``--dampers`` velocity-damper rows, random but feasible (they hold at a random
point).  Three timings per size, each the median over ``--runs`` runs of ``--calls`` problems:

* *compiled*: :func:`avsc.control.qp_solver.solve_qp_ws` called from a compiled loop (as the
  control law calls it), per problem;
* *from Python*: :func:`avsc.control.qp_solver.solve_qp` called from Python (adds numba's
  argument unboxing and the scratch allocation);
* *quadprog*: ``quadprog.solve_qp`` (the Goldfarb-Idnani dual method in compiled C/Cython) from
  Python: it cannot be called from the compiled loop.

The largest difference between the solutions is printed too (they solve the same QPs).

    python benchmarks/bench_qp_solver.py [--calls 2000] [--runs 3] [--dampers 6] [--json out.json]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit

from common import load_average, machine, save

from avsc.control.qp_solver import new_qp_work, solve_qp, solve_qp_ws


def problems(n: int, rows: int, nd: int, count: int, seed: int = 0):
    """``count`` feasible QPs of the law's shape: H (count, n, n), g, A (count, 4n + nd, n), b."""
    rng = np.random.default_rng(seed)
    m = 2 if n <= 3 else 6
    H = np.empty((count, n, n))
    g = np.empty((count, n))
    A = np.zeros((count, rows, n))
    b = np.empty((count, rows))
    for k in range(count):
        J = rng.normal(size=(m, n))
        H[k] = J.T @ J + 1e-3 * np.eye(n)
        g[k] = -J.T @ (50.0 * rng.normal(size=m))           # a task acceleration to track
        A[k, :nd] = 0.01 * rng.normal(size=(nd, n))           # h grad_q d (h = 0.01 s)
        for i in range(n):
            A[k, nd + i, i], A[k, nd + n + i, i] = -0.01, 0.01   # rate bounds
            A[k, nd + 2 * n + i, i], A[k, nd + 3 * n + i, i] = -1.0, 1.0   # acceleration bounds
        x0 = rng.uniform(-20.0, 20.0, size=n)
        b[k] = A[k] @ x0 - rng.uniform(0.0, 0.5, size=rows)
        b[k, nd + 2 * n:] = -50.0
    return H, g, A, b


@njit(cache=False)
def _compiled_loop(H, g, A, b, X):
    """Solve every problem from compiled code (one scratch, as in the control law); timed outside."""
    ws = new_qp_work(g.shape[1])
    for k in range(g.shape[0]):
        solve_qp_ws(H[k], g[k], A[k], b[k], A.shape[1], X[k], ws, 1000)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--dampers", type=int, default=6)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    import quadprog

    load0 = load_average()
    out = {"machine": machine(), "calls": args.calls, "dampers": args.dampers, "sizes": []}
    for n in (3, 7):
        rows = 4 * n + args.dampers
        H, g, A, b = problems(n, rows, args.dampers, args.calls)
        X = np.zeros((args.calls, n))
        _compiled_loop(H[:2], g[:2], A[:2], b[:2], X[:2])      # compile
        solve_qp(H[0], g[0], A[0], b[0])
        comp, py, qp = [], [], []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            _compiled_loop(H, g, A, b, X)
            comp.append((time.perf_counter() - t0) / args.calls)
            t0 = time.perf_counter()
            for k in range(args.calls):
                solve_qp(H[k], g[k], A[k], b[k])
            py.append((time.perf_counter() - t0) / args.calls)
            t0 = time.perf_counter()
            ref = [quadprog.solve_qp(H[k], -g[k], A[k].T.copy(), b[k], 0)[0] for k in range(args.calls)]
            qp.append((time.perf_counter() - t0) / args.calls)
        dev = float(max(np.abs(X[k] - ref[k]).max() / (1.0 + np.abs(ref[k]).max()) for k in range(args.calls)))
        rec = {"n": n, "constraints": rows, "compiled_us": 1e6 * statistics.median(comp),
               "from_python_us": 1e6 * statistics.median(py), "quadprog_us": 1e6 * statistics.median(qp),
               "max_rel_difference": dev}
        out["sizes"].append(rec)
        print(f"n = {n}, {rows} constraints: compiled {rec['compiled_us']:.2f} us, from Python "
              f"{rec['from_python_us']:.2f} us, quadprog {rec['quadprog_us']:.2f} us per QP; "
              f"largest relative difference {dev:.1e}")
    out["load_average"] = [load0, load_average()]
    print(f"load average {load0} -> {load_average()}")
    save(args.json, out)
    return out


if __name__ == "__main__":
    main()
