#!/usr/bin/env python3
"""The README's upper-stage steering table: problems/falcon9_leo.toml with
its upper stage's linear-tangent law replaced by other pitch laws (the rest
of the problem the same), each solved by SQP and PGM; prints the table's
rows (payload by SQP, PGM's in brackets; SQP's iterations / simulations).
Needs `cargo build --release` first.

    python3 tools/upper_stage_laws.py [path/to/post-opt]
"""
import json, pathlib, subprocess, sys, tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
FILE = ROOT / "problems" / "falcon9_leo.toml"
LAW = "steering = { pitch = { a = 0.25, b = -0.0009 } }"
VARS = ('[[optimize.variable]]\npath = "phase.upper_burn.steering.pitch.a"\ntypical = 0.1\n\n'
        '[[optimize.variable]]\npath = "phase.upper_burn.steering.pitch.b"\ntypical = 0.001\n')


def variable(name, typical):
    return f'[[optimize.variable]]\npath = "phase.upper_burn.steering.pitch.{name}"\ntypical = {typical}\n\n'


def polynomial(reference, c0, c1, terms):
    """A polynomial in the phase's time, from c0 and c1 (higher terms 0)."""
    coeffs = ", ".join(f"c{k} = {v}" for k, v in enumerate([c0, c1, 0.0, 0.0][:terms]))
    law = (f'steering = {{ reference = "{reference}", pitch = '
           f'{{ variable = "time_since_phase_s", {coeffs} }} }}')
    typical = [5.0, 0.01, 1e-4, 1e-7]
    return law, "".join(variable(f"c{k}", typical[k]) for k in range(terms))


# (label, coefficients, law, variables). The launch-frame laws start at
# −75° and −0.1°/s; the local-horizon ones at the tangent law's angle at the
# phase start, atan(0.25) = 14.0°, and its rate in the horizon fixed there,
# −0.0009 / (1 + 0.25²) rad/s = −0.049°/s.
LAWS = [
    ("linear tangent, tan θ = a + b·t (the file)", 2, LAW, VARS),
    ("bilinear tangent, (a + b·t)/(1 + d·t)", 3,
     "steering = { pitch = { a = 0.25, b = -0.0009, d = 0.0 } }",
     VARS + "\n" + variable("d", 0.001)),
    ("linear in time, launch frame (POST's pitch rate)", 2, *polynomial("launch", -75.0, -0.1, 2)),
    ("cubic in time, launch frame", 4, *polynomial("launch", -75.0, -0.1, 4)),
    ("linear in time, above the local horizon", 2, *polynomial("local_horizontal", 14.0, -0.049, 2)),
    ("cubic in time, above the local horizon", 4, *polynomial("local_horizontal", 14.0, -0.049, 4)),
]


def solve(exe, path, method):
    r = subprocess.run([exe, "solve", str(path), "--json", "--method", method],
                       capture_output=True, text=True)
    try:
        d = json.loads(r.stdout)
    except json.JSONDecodeError:
        sys.exit(f"{path} {method}: exit {r.returncode}: {r.stderr.strip()}")
    if d["status"] != "converged":
        sys.exit(f"{path} {method}: {d['status']}: {d['message']}")
    return d


def main():
    exe = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "post-opt")
    text = FILE.read_text()
    if LAW not in text or VARS not in text:
        sys.exit("the file's tangent law moved: update LAW and VARS")
    print("| upper-stage pitch | coefficients | payload [kg] | SQP iterations / simulations |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for label, n, law, vars in LAWS:
            path = pathlib.Path(tmp) / "variant.toml"
            path.write_text(text.replace(LAW, law).replace(VARS, vars))
            sqp, pgm = solve(exe, path, "sqp"), solve(exe, path, "pgm")
            payload = [d["variables"][0]["final"] for d in (sqp, pgm)]
            print(f"| {label} | {n} | {payload[0]:,.1f} ({payload[1]:,.1f}) | "
                  f"{sqp['iterations']} / {sqp['simulations']} |")


if __name__ == "__main__":
    main()
