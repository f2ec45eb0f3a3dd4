"""Drive `post-opt eval` from scipy: SLSQP on a post-opt problem file.

    python3 docs/scipy_eval.py problems/shuttle_ascent.toml [path/to/post-opt]

`post-opt eval FILE --describe` tells the variables (initial, bounds, typical
size), the objective (name, sense) and the constraints (kind eq|ineq, scale);
`post-opt eval FILE` then answers one JSON line {"ok", "f", "c"} for each
line {"x": [...]} it reads. Constraint values are value - target for
equalities and in `<= 0` form for inequalities; `f` is in the objective's own
sense (maximize means larger is better).
"""

import json
import subprocess
import sys

import numpy as np
from scipy.optimize import minimize


class PostOpt:
    """One `post-opt eval` process; evaluations cached by x."""

    def __init__(self, problem, exe="post-opt"):
        d = subprocess.run([exe, "eval", problem, "--describe"],
                           check=True, capture_output=True, text=True)
        self.describe = json.loads(d.stdout)
        self.proc = subprocess.Popen([exe, "eval", problem], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        self.cache = {}
        self.evaluations = 0

    def __call__(self, x):
        key = tuple(float(v) for v in x)
        if key not in self.cache:
            self.proc.stdin.write(json.dumps({"x": list(key)}) + "\n")
            answer = json.loads(self.proc.stdout.readline())
            self.evaluations += 1
            if not answer["ok"]:
                raise RuntimeError(answer["error"])
            self.cache[key] = answer
        return self.cache[key]

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def solve(problem, exe="post-opt"):
    sim = PostOpt(problem, exe)
    d = sim.describe
    typical = np.array([v["typical"] for v in d["variables"]])
    x0 = np.array([v["initial"] for v in d["variables"]])
    # Optimize in scaled variables u = x / typical.
    to_x = lambda u: u * typical
    bounds = [((v["lower"] / v["typical"]) if v["lower"] is not None else None,
               (v["upper"] / v["typical"]) if v["upper"] is not None else None)
              for v in d["variables"]]
    sign = -1.0 if d["objective"] and d["objective"]["sense"] == "maximize" else 1.0
    # Objective scaled so that a 0.1 % change is 1 (SLSQP's tolerances are absolute).
    f_scale = 1e-3 * abs(sim(x0)["f"] or 1.0) if d["objective"] else 1.0
    objective = (lambda u: sign * sim(to_x(u))["f"] / f_scale) if d["objective"] \
        else (lambda u: 0.5 * float(np.dot(u - x0 / typical, u - x0 / typical)))
    constraints = []
    for i, c in enumerate(d["constraints"]):
        scale = c["scale"]
        if c["kind"] == "eq":
            constraints.append({"type": "eq", "fun": lambda u, i=i, s=scale: sim(to_x(u))["c"][i] / s})
        else:  # scipy wants fun >= 0; post-opt gives c <= 0
            constraints.append({"type": "ineq", "fun": lambda u, i=i, s=scale: -sim(to_x(u))["c"][i] / s})
    result = minimize(objective, x0 / typical, method="SLSQP", bounds=bounds,
                      constraints=constraints,
                      options={"maxiter": 200, "ftol": 1e-7, "eps": 1e-6})
    x = to_x(result.x)
    final = sim(x)
    sim.close()
    return result, x, final, sim.evaluations


if __name__ == "__main__":
    problem = sys.argv[1]
    exe = sys.argv[2] if len(sys.argv) > 2 else "post-opt"
    result, x, final, evaluations = solve(problem, exe)
    print(json.dumps({
        "success": bool(result.success),
        "message": result.message,
        "iterations": int(result.nit),
        "simulations": evaluations,
        "f": final["f"],
        "c": final["c"],
        "x": list(x),
    }))
