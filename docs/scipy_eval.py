"""Drive `post-opt eval` from scipy: SLSQP on a post-opt problem file.

    python3 docs/scipy_eval.py problems/shuttle_ascent.toml [path/to/post-opt]

`post-opt eval FILE --describe` tells the variables (initial, bounds, typical
size), the objective (name, sense) and the constraints (kind eq|ineq, scale);
`post-opt eval FILE` then answers one JSON line {"ok", "f", "c"} for each
line {"x": [...]} it reads, and with {"x": [...], "jacobian": true} also
"grad" (df/dx) and "jac" (dc/dx), by the finite differences post-opt's own
solvers take (in parallel, reusing the phases a perturbation leaves alone).
Constraint values are value - target for equalities and in `<= 0` form for
inequalities; `f` is in the objective's own sense (maximize means larger is
better). A point that cannot be flown answers {"ok": false, "error": ...}:
the driver gives SLSQP a bad value there, so that its line search steps back.
"""

import json
import subprocess
import sys

import numpy as np
from scipy.optimize import minimize

# What a point that cannot be flown looks like to SLSQP: far worse than any
# point that can, in the objective and in every constraint.
REJECTED = 1e10


class PostOpt:
    """One `post-opt eval` process; answers cached by x."""

    def __init__(self, problem, exe="post-opt"):
        d = subprocess.run([exe, "eval", problem, "--describe"],
                           check=True, capture_output=True, text=True)
        self.describe = json.loads(d.stdout)
        self.proc = subprocess.Popen([exe, "eval", problem], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        self.cache = {}
        self.simulations = 0
        self.rejected = 0

    def __call__(self, x, jacobian=False):
        """The answer at x (with derivatives when asked); ok is False for a
        point that cannot be flown."""
        key = tuple(float(v) for v in x)
        cached = self.cache.get(key)
        if cached is None or (jacobian and cached["ok"] and "jac" not in cached):
            request = {"x": list(key)}
            if jacobian:
                request["jacobian"] = True
            self.proc.stdin.write(json.dumps(request) + "\n")
            answer = json.loads(self.proc.stdout.readline())
            self.simulations += answer.get("simulations", 1)
            if not answer["ok"]:
                self.rejected += 1
            self.cache[key] = cached = answer
        return cached

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def solve(problem, exe="post-opt"):
    sim = PostOpt(problem, exe)
    d = sim.describe
    n = len(d["variables"])
    typical = np.array([v["typical"] for v in d["variables"]])
    x0 = np.array([v["initial"] for v in d["variables"]])
    u0 = x0 / typical
    # Optimize in scaled variables u = x / typical.
    to_x = lambda u: u * typical
    bounds = [((v["lower"] / v["typical"]) if v["lower"] is not None else None,
               (v["upper"] / v["typical"]) if v["upper"] is not None else None)
              for v in d["variables"]]
    sign = -1.0 if d["objective"] and d["objective"]["sense"] == "maximize" else 1.0
    start = sim(x0)
    if not start["ok"]:
        raise SystemExit(f"the start cannot be flown: {start['error']}")
    # Objective scaled so that a 0.1 % change is 1 (SLSQP's tolerances are absolute).
    f_scale = 1e-3 * abs(start["f"] or 1.0) if d["objective"] else 1.0

    if d["objective"]:
        def objective(u):
            a = sim(to_x(u))
            return sign * a["f"] / f_scale if a["ok"] else REJECTED

        def objective_grad(u):
            a = sim(to_x(u), jacobian=True)
            if not a["ok"]:
                return np.zeros(n)
            return sign * np.array(a["grad"]) * typical / f_scale
    else:  # targeting: the smallest scaled change
        objective = lambda u: 0.5 * float(np.dot(u - u0, u - u0))
        objective_grad = lambda u: u - u0

    constraints = []
    for i, c in enumerate(d["constraints"]):
        # scipy wants fun >= 0 for inequalities; post-opt gives c <= 0.
        k = (1.0 if c["kind"] == "eq" else -1.0) / c["scale"]

        def fun(u, i=i, k=k):
            a = sim(to_x(u))
            return k * a["c"][i] if a["ok"] else -REJECTED

        def jac(u, i=i, k=k):
            a = sim(to_x(u), jacobian=True)
            if not a["ok"]:
                return np.zeros(n)
            return k * np.array(a["jac"][i]) * typical

        constraints.append({"type": c["kind"], "fun": fun, "jac": jac})
    result = minimize(objective, u0, jac=objective_grad, method="SLSQP", bounds=bounds,
                      constraints=constraints, options={"maxiter": 200, "ftol": 1e-7})
    x = to_x(result.x)
    final = sim(x)
    sim.close()
    return result, x, final, sim


if __name__ == "__main__":
    problem = sys.argv[1]
    exe = sys.argv[2] if len(sys.argv) > 2 else "post-opt"
    result, x, final, sim = solve(problem, exe)
    print(json.dumps({
        "success": bool(result.success),
        "message": result.message,
        "iterations": int(result.nit),
        "simulations": sim.simulations,
        "rejected": sim.rejected,
        "f": final.get("f"),
        "c": final.get("c"),
        "x": list(x),
    }))
