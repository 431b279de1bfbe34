"""House rules below the CLI: the library prints nothing, exits nothing and leaves matplotlib's state alone."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ("pushdata", "pushmodels", "pushcontrol")
# modules only the CLI may use: terminal output, exiting, and pyplot's global figure manager
CLI_ONLY_MODULES = ("rich", "tqdm", "typer", "click", "matplotlib.pyplot")


def _library_files() -> list[Path]:
    return sorted(path for package in LIBRARY for path in (ROOT / package).rglob("*.py"))


def _offences(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        where = f"{path.relative_to(ROOT)}:{getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Import | ast.ImportFrom):
            modules = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            if isinstance(node, ast.ImportFrom) and node.module == "matplotlib":
                modules += [f"matplotlib.{a.name}" for a in node.names]
            found += [f"{where} imports {m}" for m in modules
                      if any(m == banned or m.startswith(banned + ".") for banned in CLI_ONLY_MODULES)]
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else ast.unparse(func)
            # (os._exit is allowed: collector worker processes use it to end with their parent)
            if name in ("print", "exit", "quit", "sys.exit", "matplotlib.use", "breakpoint"):
                found.append(f"{where} calls {name}()")
        elif isinstance(node, ast.Raise) and node.exc is not None and "SystemExit" in ast.unparse(node.exc):
            found.append(f"{where} raises SystemExit")
        elif isinstance(node, ast.Attribute) and ast.unparse(node) in ("sys.stdout", "sys.stderr"):
            found.append(f"{where} uses {ast.unparse(node)}")
    return found


def test_nothing_below_the_cli_prints_exits_or_switches_the_matplotlib_backend() -> None:
    offences = [o for path in _library_files() for o in _offences(path)]
    assert not offences, "only cli/ may print, exit or draw progress bars:\n" + "\n".join(offences)


_PLOTS_IN_A_NOTEBOOK_LIKE_PROCESS = """
import matplotlib
matplotlib.use("svg")  # a caller's backend that is not Agg
from types import SimpleNamespace
import numpy as np
from pushcontrol.plotting import plot_runs
from pushdata import get_shape
from pushdata.shapes.plotting import plot_shape
from pushmodels.plots import comparison_png, loss_curve_png, plot_comparison, plot_loss_curve

shape = get_shape("U")
task = SimpleNamespace(name="forward", start=(0.55, -0.15, 0.0), goal=(0.55, 0.15, 0.0), obstacles=())
run = SimpleNamespace(states=np.array([task.start, task.goal]), success=True, steps=1, reason="success")
figures = [plot_shape(shape), plot_runs([run], task, shape), plot_loss_curve([0.02, 0.01], [0.03, 0.02]),
           plot_comparison(["a"], [1.0], [2.0], [[1.0, 2.0]])]
loss_curve_png([0.02, 0.01], [0.03, 0.02])
comparison_png(["a"], [1.0], [2.0], [[1.0, 2.0]])
import matplotlib.pyplot as plt
print(matplotlib.get_backend(), len(plt.get_fignums()), sorted({type(f).__name__ for f in figures}))
"""


@pytest.mark.slow
def test_plot_functions_leave_the_callers_backend_and_pyplot_alone() -> None:
    result = subprocess.run([sys.executable, "-c", _PLOTS_IN_A_NOTEBOOK_LIKE_PROCESS], capture_output=True,
                            text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["svg", "0", "['Figure']"]


def test_plot_functions_draw_on_the_axes_they_are_given(tmp_path: Path) -> None:
    from types import SimpleNamespace

    import numpy as np
    from matplotlib.figure import Figure

    from pushcontrol.plotting import plot_runs
    from pushdata import get_shape
    from pushdata.shapes.plotting import plot_shape
    from pushmodels.plots import plot_comparison, plot_loss_curve

    shape = get_shape("L")
    task = SimpleNamespace(name="t", start=(0.5, -0.1, 0.0), goal=(0.5, 0.1, 1.0), obstacles=())
    run = SimpleNamespace(states=np.array([task.start, task.goal]), success=False, steps=1, reason="budget")
    fig = Figure()
    axes = fig.subplots(1, 3)
    sub = fig.subfigures(1, 1)  # plot_comparison takes a (sub)figure: it needs two axes
    assert plot_shape(shape, ax=axes[0]) is fig
    assert plot_runs([run], task, shape, ax=axes[1]) is fig
    assert plot_loss_curve([0.02, 0.01], [0.03, 0.02], ax=axes[2]) is fig
    assert plot_comparison(["a", "b"], [1.0, 2.0], [2.0, 3.0], [[1.0], [2.0]], fig=sub) is fig
    assert all(ax.has_data() for ax in axes) and len(sub.axes) == 2
    assert len(fig.axes) == 5  # nothing drew on a figure of its own
    written = tmp_path / "deep" / "L.png"
    assert plot_shape(shape, written) is not fig and written.read_bytes().startswith(b"\x89PNG")
