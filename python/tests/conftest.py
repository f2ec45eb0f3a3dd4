"""Shared fixtures: the repository, and the `post-opt` command the results
are compared with (POST_OPT_EXE, else the release build under
CARGO_TARGET_DIR or the repository's target/)."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHUTTLE = REPO / "problems" / "shuttle_ascent.toml"
EXAMPLE = REPO / "docs" / "example.toml"
# A user's launcher whose solve moves its upper stage's ending (a note says so).
SWITCHING = REPO / "tests" / "data" / "three_stage_switching_end.toml"


def _exe():
    if os.environ.get("POST_OPT_EXE"):
        return pathlib.Path(os.environ["POST_OPT_EXE"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "post-opt"


@pytest.fixture(scope="session")
def cli():
    """Runs `post-opt ARGS...` from the repository root: (exit code,
    stdout, stderr)."""
    exe = _exe()
    if not exe.is_file():
        pytest.fail(f"no post-opt binary at {exe}: run `cargo build --release` "
                    "or set POST_OPT_EXE")

    def run(*args, cwd=REPO):
        p = subprocess.run([str(exe), *map(str, args)], cwd=cwd,
                           capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """`post-opt ARGS... --json`'s document."""

    def run(*args):
        code, out, err = cli(*args)
        assert out, err
        return json.loads(out)

    return run


def cli_error(stderr):
    """The message of the CLI's `error: ...` line."""
    lines = [l for l in stderr.splitlines() if l.startswith("error: ")]
    assert lines, stderr
    return lines[-1][len("error: "):]


def _nan(x):
    return x is None or (isinstance(x, float) and x != x)


def same(a, b):
    """Equal to the bit, a JSON null standing for a NaN."""
    if _nan(a) or _nan(b):
        return _nan(a) and _nan(b)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b
