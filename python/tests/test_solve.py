"""Problem.solve against `post-opt solve --json`: the same solve, to the bit."""

import pytest

import post_opt
from conftest import EXAMPLE, SHUTTLE, SWITCHING, same

# What differs between two runs of one solve.
CLOCK = {"wall_time_s"}


def record(d):
    return {k: v for k, v in d.items() if k not in CLOCK}


@pytest.mark.parametrize(
    "path, method", [(SHUTTLE, None), (EXAMPLE, "pgm"), (SWITCHING, None)]
)
def test_a_solve_is_the_clis(path, method, cli_json):
    args = ["solve", path, "--json"] + (["--method", method] if method else [])
    doc = cli_json(*args)
    result = post_opt.load(path).solve(method)
    assert result.status == doc["status"] == "converged"
    assert result.objective == doc["objective"]
    assert result.iterations == doc["iterations"]
    assert result.simulations == doc["simulations"]
    assert list(result.x) == [v["final"] for v in doc["variables"]]
    assert same(result.history, doc["history"])
    assert same(result.final, doc["final"])
    assert same(record(result.to_dict()), record(doc))
    if path == SWITCHING:
        assert any(
            n.startswith("phase 's3_burn' ends by propellant_mass_kg = 0")
            for n in result.to_dict()["notes"]
        )


def test_the_shuttle_solve_has_the_readmes_figures():
    result = post_opt.load(SHUTTLE).solve()
    assert (result.iterations, result.simulations) == (12, 179)
    assert abs(result.objective - 7883.311) < 1e-3
    assert result.converged and result.method == "sqp"
    assert result.run.status == "completed"
    assert len(result.run.trajectory["time_s"]) > 0
    assert result.run.final["velocity_inertial_norm_mps"] == result.objective


def test_the_solved_toml_is_what_write_solved_writes_and_flies_the_optimum(cli, tmp_path):
    out = tmp_path / "solved.toml"
    code, _, err = cli("solve", SHUTTLE, "--write-solved", out)
    assert code == 0, err
    result = post_opt.load(SHUTTLE).solve()
    assert result.solved_toml == out.read_text()
    flown = post_opt.loads(result.solved_toml).simulate(record=False)
    assert flown.final["velocity_inertial_norm_mps"] == result.objective


def test_settings_override_the_files():
    result = post_opt.load(SHUTTLE).solve(max_iterations=2)
    assert result.status == "max_iterations" and result.iterations == 2
    assert not result.converged
    with pytest.raises(post_opt.InputError, match="unknown setting 'max_iter'"):
        post_opt.load(SHUTTLE).solve(max_iter=2)
    with pytest.raises(post_opt.InputError, match="max_step must be positive"):
        post_opt.load(SHUTTLE).solve(max_step=-1.0)
    with pytest.raises(post_opt.InputError, match="unknown method 'newton'"):
        post_opt.load(SHUTTLE).solve("newton")


def test_with_values_solves_the_varied_problem_as_a_batch_case_does(cli, tmp_path):
    out = tmp_path / "b.jsonl"
    code, _, err = cli("batch", SHUTTLE, "--sweep", "launch.azimuth_deg=85:85:1",
                       "--out", out, "--quiet")
    assert code == 0, err
    import json
    line = json.loads(out.read_text())
    result = post_opt.load(SHUTTLE).with_values({"launch.azimuth_deg": 85.0}).solve()
    assert (result.objective, result.iterations, result.simulations) == \
        (line["objective"], line["iterations"], line["simulations"])
