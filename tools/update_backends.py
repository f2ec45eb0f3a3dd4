#!/usr/bin/env python3
"""Regenerates docs/backends.md: every optimization method on every problem
of the library, and the shuttle from a cold start, as `post-opt compare
--methods all --markdown` prints them.

    CARGO_TARGET_DIR=target/ipopt cargo build --release --features ipopt
    python3 tools/update_backends.py target/ipopt/release/post-opt

Without a binary built with the `ipopt` feature the IPOPT rows are missing
(the command notes it). Wall times are of the machine it runs on; the rest
(status, objective, violation, iterations, simulations) is deterministic.
"""
import pathlib, platform, re, subprocess, sys, tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "backends.md"

INTRO = """# Optimization backends side by side

Every method post-opt has, on every problem of the library and on the
shuttle from a cold start (its eight pitch rates at half POST's values).
All of them solve the same scaled problem (variables in units of their
`typical`, constraints in units of their tolerance) with the same
finite-difference derivatives (the file's `fd` and `fd_step`, columns in
parallel, phase reuse) and the same bounds; `max_iterations` is each file's.
A method stops where its own test says it is done, or where post-opt's KKT
test (the built-in methods' own) does. `objective` and `max viol` (in
tolerances) are those of the reported point, the best one flown (`point`:
the last iterate, an earlier one, or a refused trial step). Targeting
problems (no objective) show the scaled change ½‖Δu‖². Made by
`tools/update_backends.py` ({machine}); wall times are that machine's.

- **sqp** (default): SQP with a damped-BFGS Lagrangian Hessian (from finite
  differences at the start for up to 12 variables), an elastic QP solved by
  Clarabel, a trust region and second-order corrections. Needs nothing
  beyond the build. Converges on every problem here, with the fewest or
  nearly the fewest simulations, and is the one that copes with the
  CADAC SSTO's tight, curved targets (70 simulations; IPOPT 524, SLSQP
  runs out of iterations).
- **pgm**: POST's projected-gradient method (PGM.md), its steps along
  projected conjugate gradients while the active set stays. First-order:
  1.4 to 8 times SQP's simulations on these problems, but it never needs a
  Hessian and it is the method POST users know.
- **slsqp**: Kraft's SLSQP (the algorithm behind scipy's), the pure-Rust
  crate `slsqp` (MIT). On small, mildly nonlinear problems it takes the
  fewest simulations (the example, the gravity turn, Falcon 9, the shuttle
  from POST's rates). It has no trust region (`max_step` does not bind it)
  and asks for gradients at line-search points it may then refuse; on the
  CADAC SSTO it does not converge.
- **cobyla**: Powell's derivative-free COBYLA, the pure-Rust crate `cobyla`
  (MIT). One simulation per iteration and no derivatives: a baseline for
  outputs too rough for finite differences. Within the files' iteration
  limits it converges only on the small problems; give it thousands of
  iterations (the shuttle: 2,485) and it ends near the optimum, to the
  size of its last simplex.
- **ipopt**: the interior-point solver IPOPT through the crate `ipopt`
  (MIT/Apache-2.0) and Debian's `coinor-libipopt-dev` (EPL), behind the
  cargo feature `ipopt`. With finite-difference Jacobians and a
  quasi-Newton Hessian it needs the fewest simulations on the air launch
  and three to four times SQP's on the shuttle; it is the solver trajectory
  people trust most, and the one that scales to large problems.

On the shuttle every gradient method ends within 0.006 m/s of the best
objective (SLSQP's 7,883.3124 from POST's rates, which spends almost all of
a tolerance; the optimum on the constraint surface is 7,883.3109, which
SLSQP reaches with tolerances a hundred times tighter): PGM 0.001 below it
from POST's rates and 0.006 from the cold start.

"""


def cold_shuttle(dir):
    """problems/shuttle_ascent.toml with every pitch rate halved."""
    text = (ROOT / "problems" / "shuttle_ascent.toml").read_text()
    out = []
    for line in text.split("\n"):
        if line.startswith("steering.pitch") and "c1 =" in line:
            line = re.sub(r"(c1 = )(-?[0-9.eE+-]+)",
                          lambda m: m.group(1) + repr(float(m.group(2)) * 0.5), line)
        out.append(line)
    path = pathlib.Path(dir) / "shuttle_cold_start.toml"
    path.write_text("\n".join(out))
    return path


def main():
    exe = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "post-opt")
    with tempfile.TemporaryDirectory() as tmp:
        files = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "problems").glob("*.toml")
                       if re.search(r"^\[optimize\]", p.read_text(), re.M))
        files.append("docs/example.toml")
        cold = cold_shuttle(tmp)
        files.append(str(cold))
        r = subprocess.run([exe, "compare", *files, "--methods", "all", "--markdown"],
                           cwd=ROOT, capture_output=True, text=True)
        if r.returncode not in (0, 3, 5):
            sys.exit(f"compare failed ({r.returncode}):\n{r.stderr}")
        tables = r.stdout.replace(f"### {cold}", "### the shuttle from a cold start (rates halved)")
    machine = f"{platform.machine()}, {platform.system()}"
    OUT.write_text(INTRO.format(machine=machine) + tables)
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
