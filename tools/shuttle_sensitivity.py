#!/usr/bin/env python3
"""How the shuttle ascent's state at the end of phase 10 (t = 437.457 s)
compares with the original POST printout, and how much single model inputs
move it. Needs `cargo build --release` first; reads POST's printed points
from tests/data/ (post_shuttle_trajectory.toml, post_shuttle_burnout.toml).

    python3 tools/shuttle_sensitivity.py

Prints, per variant: altitude (|r| − R), speed and flight-path-angle
differences from POST, the position error, and the end time; then the
altitude, speed and time differences at burnout (end of phase 11)."""
import json, math, pathlib, re, subprocess, tempfile, tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "post-opt"
DATA = ROOT / "tests" / "data"
# POST's state at the end of phase 10 (t = 437.457 s), in SI.
_END10 = tomllib.loads((DATA / "post_shuttle_trajectory.toml").read_text())["point"][2]
REF_R = _END10["position_inertial_m"]
REF_V = _END10["velocity_inertial_mps"]
R = 20925741 * 0.3048


def stats(r, v):
    rn = math.sqrt(sum(x * x for x in r))
    vn = math.sqrt(sum(x * x for x in v))
    fpa = math.degrees(math.asin(sum(a * b for a, b in zip(r, v)) / (rn * vn)))
    return rn - R, vn, fpa


REF = stats(REF_R, REF_V)
# POST's burnout (end of phase 11), printed in feet.
_BURNOUT = tomllib.loads((DATA / "post_shuttle_burnout.toml").read_text())["point"][0]
BURNOUT_R = [x * 0.3048 for x in _BURNOUT["position_inertial_ft"]]
BURNOUT_V = [x * 0.3048 for x in _BURNOUT["velocity_inertial_ftps"]]
BURNOUT_T = _END10["time_s"] + _BURNOUT["time_since_event_s"]
BURNOUT = stats(BURNOUT_R, BURNOUT_V)


def run(text, label):
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(text)
    out = subprocess.run([str(BIN), "simulate", f.name, "--json"], capture_output=True, text=True).stdout
    s = json.loads(out)["phases"][9]["end"]
    alt, v, fpa = stats(s["position_inertial_m"], s["velocity_inertial_mps"])
    dr = math.sqrt(sum((a - b) ** 2 for a, b in zip(s["position_inertial_m"], REF_R)))
    b = json.loads(out)["phases"][10]["end"]
    b_alt, b_v, _ = stats(b["position_inertial_m"], b["velocity_inertial_mps"])
    print(f"{label:34s} dalt={alt - REF[0]:9.2f} m  dv={v - REF[1]:8.3f} m/s  dfpa={fpa - REF[2]:8.4f} deg"
          f"  |dr|={dr:8.2f} m  t={s['time_s']:.6f}"
          f"  | burnout dalt={b_alt - BURNOUT[0]:8.2f} m dv={b_v - BURNOUT[1]:7.3f} m/s"
          f" dt={1e3 * (b['time_s'] - BURNOUT_T):6.2f} ms")


def scale_table(text, which, vehicle, factor):
    parts = text.split("[[vehicle]]")
    v = parts[vehicle + 1]
    i = v.index(f"[vehicle.aero.{which}]")
    j = v.index("data = [", i)
    k = v.index("],\n]", j)
    seg = re.sub(r"-?\d+\.?\d*(e-?\d+)?", lambda m: repr(float(m.group(0)) * factor), v[j:k])
    parts[vehicle + 1] = v[:j] + seg + v[k:]
    return "[[vehicle]]".join(parts)


base = (ROOT / "problems" / "shuttle_ascent.toml").read_text()
as_post = base.replace('integrator = "rk4"', 'integrator = "rk4"\nlocate_switches = false')
run(as_post, "as POST (switches not located)")
run(base, "switches located (default)")
run(scale_table(as_post, "cd", 0, 1.01), "as POST, stage-1 CD x1.01")
run(as_post.replace('model = "spherical"', 'model = "spherical"\nmu_m3ps2 = %r' % (1.4076539e16 * 0.3048**3 * 1.0001)), "as POST, mu x1.0001")
run(as_post.replace("[0.263, 0.338, 0.11, 0.302", "[0.263, 0.338, 0.31, 0.302"), "as POST, CD(M0.7, a=-5) 0.11->0.31")
run(scale_table(as_post, "cl", 1, 0.88), "as POST, stage-2 CL x0.88")
run(as_post.replace("step_s = 20.0", "step_s = 20.0\nlocate_switches = true"), "as POST, stage 2 switches located")
run(as_post.replace("step_s = 20.0", "step_s = 1.0"), "as POST, stage 2 at 1-s steps")
