"""Property-based fuzz of the CLI's inputs (issue 9): shape files, task files and option values.

Every generated input is invalid by construction (a valid base with at least one corruption), and every
run must end the same way: exit code 1, exactly one ``Error: ...`` line on stderr, no traceback, and no
file left behind. No simulator runs on these paths (each command refuses before it would start one), so
the whole module takes a few seconds.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pushctl.main import app

runner = CliRunner()
FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)

SQUARE = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]
JSON_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                         st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=12))
JSON_VALUES = st.recursive(JSON_SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                                  st.dictionaries(st.text(max_size=5), inner,
                                                                                  max_size=3)), max_leaves=8)


def _assert_refused(args: list[str], folder: Path, keep: set[str]) -> None:
    """Run ``pushctl args`` in ``folder``: one error line, exit 1, no traceback, only ``keep`` left there."""
    result = runner.invoke(app, args)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == 1, (args, result.output, result.exception)
    assert isinstance(result.exception, SystemExit), (args, result.exception)
    assert len(lines) == 1 and lines[0].startswith("Error: "), (args, result.stderr)
    assert "Traceback" not in result.output
    left = {str(p.relative_to(folder)) for p in folder.rglob("*")}
    assert left == keep, (args, left - keep)


class _InFreshFolder:
    """Each example runs in its own empty folder (hypothesis reuses the test's function-scoped fixtures)."""

    def __enter__(self) -> Path:
        self._old = os.getcwd()
        self._tmp = tempfile.TemporaryDirectory()
        os.chdir(self._tmp.name)
        return Path(self._tmp.name)

    def __exit__(self, *exc: object) -> None:
        os.chdir(self._old)
        self._tmp.cleanup()


# ---------------------------------------------------------------------- shape files
_BAD_FLOAT = st.one_of(st.text(max_size=8), st.booleans(), st.none(), st.lists(st.floats(0, 1), max_size=2),
                       st.floats(1e3, 1e300), st.floats(-1e300, -1e-3))
_BAD_INT = st.one_of(st.text(max_size=8), st.booleans(), st.none(),
                     st.floats(0.1, 1e6).filter(lambda v: not float(v).is_integer()),
                     st.integers(-10**12, 3), st.integers(5000, 10**18))
_BAD_NAME = st.one_of(st.text(min_size=1, max_size=20).filter(lambda s: any(c in s for c in "/\\ .\0$*") or
                                                              s.startswith((".", "-"))),
                      st.sampled_from(["../../victim/x", "/tmp/abs", "..", "", "a" * 80]),
                      st.integers(), st.lists(st.text(max_size=3), max_size=2))
_BAD_VERTICES = st.one_of(
    st.lists(st.lists(st.floats(-0.05, 0.05), min_size=2, max_size=2), max_size=2),  # fewer than 3
    st.lists(st.lists(JSON_SCALARS, min_size=0, max_size=3), min_size=3, max_size=6).filter(
        lambda v: not all(len(p) == 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
                          for p in v)),
    st.builds(lambda k, d: [[k * t, d * t] for t in range(5)], st.floats(0.01, 0.05), st.floats(-0.05, 0.05)),
    st.lists(st.lists(st.floats(1.0, 1e6), min_size=2, max_size=2), min_size=3, max_size=5),  # metres vs mm
    JSON_SCALARS,
)


@st.composite
def _bad_shape_documents(draw: Any) -> str:
    """The text of a shape file with at least one thing wrong."""
    kind = draw(st.sampled_from(["field", "field", "field", "unknown_key", "not_object", "not_json", "deep"]))
    if kind == "not_json":
        return draw(st.text(max_size=30).filter(lambda s: not _parses(s))) or "{"
    if kind == "deep":
        depth = draw(st.integers(2000, 50_000))
        return "[" * depth + "]" * depth
    if kind == "not_object":
        return json.dumps(draw(st.one_of(JSON_SCALARS, st.lists(JSON_SCALARS, max_size=4))))
    document: dict[str, Any] = {"vertices": SQUARE}
    if kind == "unknown_key":
        document[draw(st.sampled_from(["colour", "Mass", "vertex", "__class__", "units2"]))] = draw(JSON_VALUES)
    else:
        key = draw(st.sampled_from(["vertices", "name", "units", "mass", "friction", "thickness", "pusher_radius",
                                    "n_perimeter", "n_cloud", "cloud_seed"]))
        strategy = {"vertices": _BAD_VERTICES, "name": _BAD_NAME,
                    "units": st.one_of(st.text(max_size=4).filter(lambda s: s not in ("m", "cm", "mm")),
                                       JSON_SCALARS.filter(lambda v: not isinstance(v, str))),
                    "n_perimeter": _BAD_INT, "n_cloud": _BAD_INT,
                    "cloud_seed": st.one_of(st.text(max_size=3), st.integers(-10**6, -1), st.floats(0.5, 0.9))
                    }.get(key, _BAD_FLOAT)
        document[key] = draw(strategy)
    return json.dumps(document)


def _parses(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


@FUZZ
@given(document=_bad_shape_documents())
def test_bad_shape_files_are_refused_cleanly(document: str) -> None:
    with _InFreshFolder() as folder:
        Path("part.json").write_text(document)
        _assert_refused(["shape", "show", "part.json", "--out", "out/part.png"], folder, {"part.json"})


# ---------------------------------------------------------------------- task files
_GOOD_TASK = {"name": "t", "description": "fuzz", "start": [0.5, -0.1, 0.0], "goal": [0.5, 0.1, 0.0],
              "max_steps": 10, "tolerance": 0.05}


@st.composite
def _bad_task_documents(draw: Any) -> tuple[str, str]:
    """``(suffix, text)`` of a task file with at least one thing wrong."""
    suffix = draw(st.sampled_from([".json", ".toml"]))
    kind = draw(st.sampled_from(["field", "field", "field", "obstacle", "unknown_key", "not_parsable"]))
    if kind == "not_parsable":
        return suffix, draw(st.sampled_from(["{", "[[", "start = ", "= 3", "\x00\x01", "{\"start\": [1,}"]))
    document: dict[str, Any] = dict(_GOOD_TASK)
    if kind == "unknown_key":
        document[draw(st.sampled_from(["goals", "Start", "obstacle", "budget"]))] = 1
    elif kind == "obstacle":
        box = {"centre": [0.45, 0.0], "size": [0.1, 0.06], "yaw": 0.0}
        key = draw(st.sampled_from(["centre", "size", "yaw"]))
        box[key] = draw(st.one_of(st.text(max_size=3), st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=4),
                                  st.just([2.0, 0.1]) if key == "size" else st.just("x"),
                                  st.just([-0.1, 0.1]) if key == "size" else st.just([1.0])))
        document["obstacles"] = [box]
    else:
        key = draw(st.sampled_from(["start", "goal", "max_steps", "tolerance", "name"]))
        bad = {"start": st.one_of(st.lists(st.floats(-1, 1), max_size=2), st.just([5.0, 5.0, 0.0]),
                                  st.text(max_size=4), st.just([0.5, "y", 0.0])),
               "goal": st.one_of(st.lists(st.floats(-1, 1), min_size=4, max_size=5), st.just([-3.0, 0.0, 0.0])),
               "max_steps": st.one_of(st.integers(-100, 0), st.integers(10**7, 10**12), st.text(max_size=3),
                                      st.floats(1.5, 9.5)),
               "tolerance": st.one_of(st.floats(-1, 0), st.floats(10, 1e9), st.text(max_size=3)),
               "name": st.one_of(st.integers(), st.lists(st.integers(), max_size=2))}[key]
        document[key] = draw(bad)
    return suffix, json.dumps(document) if suffix == ".json" else _toml(document)


def _toml(document: dict[str, Any]) -> str:
    lines, tables = [], []
    for key, value in document.items():
        if key == "obstacles":
            tables += ["[[obstacles]]"] + [f"{k} = {json.dumps(v)}" for k, v in value[0].items()]
        else:
            lines.append(f"{key} = {json.dumps(value)}")
    return "\n".join(lines + tables) + "\n"


@FUZZ
@given(task=_bad_task_documents())
def test_bad_task_files_are_refused_cleanly(task: tuple[str, str]) -> None:
    suffix, text = task
    with _InFreshFolder() as folder:
        Path(f"task{suffix}").write_text(text)
        _assert_refused(["control", "run", "--task", f"task{suffix}", "--quiet"], folder, {f"task{suffix}"})


# ---------------------------------------------------------------------- option values
_BUILD_OPTIONS = {
    "--trajectories": st.one_of(st.integers(-10**6, 0), st.integers(10**7 + 1, 10**20)),
    "--steps": st.one_of(st.integers(-100, 0), st.integers(10**4 + 1, 10**9)),
    "--workers": st.one_of(st.integers(-8, 0), st.integers(1025, 10**6)),
    "--seed": st.one_of(st.integers(-10**20, -1), st.integers(2**63, 10**30)),
    "--shard-size": st.integers(-10**6, 0),
    "--backend": st.text(min_size=1, max_size=8).filter(lambda s: s not in ("local", "ray") and not s.startswith("-")),
}
_RUN_OPTIONS = {
    "--seed": st.one_of(st.integers(-10**20, -1), st.integers(2**63, 10**30)),
    "--samples": st.one_of(st.integers(-10**6, 0), st.integers(200_001, 10**12)),
    "--horizon": st.one_of(st.integers(-100, 0), st.integers(51, 10**9)),
    "--runs": st.one_of(st.integers(-100, 0), st.integers(10_001, 10**9)),
    "--start-noise": st.one_of(st.floats(-1e9, -1e-6), st.floats(0.1001, 1e9), st.just(math.inf)),
    "--angle-noise": st.one_of(st.floats(-1e9, -1e-6), st.floats(3.2, 1e9)),
    "--device": st.sampled_from(["meta", "mps", "xla", "cuda:99", "gpu", "cpu:x"]),
    "--strategy": st.sampled_from(["rounded", "cat", "uniform"]),
    "--render": st.sampled_from(["x.txt", "/proc/pushctl/x.gif", "/dev/full", "a.png"]),
    "--plot": st.sampled_from(["x.gif", "/proc/pushctl/x.png", "plot", "/dev/null"]),
}


@FUZZ
@given(data=st.data())
def test_bad_option_values_are_refused_cleanly(data: Any) -> None:
    command = data.draw(st.sampled_from(["build", "run"]))
    options = _BUILD_OPTIONS if command == "build" else _RUN_OPTIONS
    option = data.draw(st.sampled_from(sorted(options)))
    value = str(data.draw(options[option]))
    args = (["dataset", "build", "--shape", "U", "--trajectories", "2", "--out", "o.h5"] if command == "build"
            else ["control", "run", "--quiet"]) + [option, value]
    with _InFreshFolder() as folder:
        _assert_refused(args, folder, set())
