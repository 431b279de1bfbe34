"""Reproducing the paper's tables: a tiny real grid end to end, and the table rendering on its own."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from pushcontrol.reproduce import (
    PAPER_STEPS,
    CellSummary,
    ReproduceConfig,
    RunRecord,
    load_dynamics,
    markdown_tables,
    reproduce,
    summarize,
)
from pushcontrol.run import RunConfig, run_seed
from pushdata.errors import ConfigError
from pushmodels import CheckpointError


@pytest.mark.slow
def test_a_one_cell_grid_writes_our_numbers_beside_the_papers(tmp_path: Path) -> None:
    config = ReproduceConfig(tasks=("forward",), shapes=("U",), models=("deep",), runs=1, seed=2)
    seen: list[RunRecord] = []
    result = reproduce(config, tmp_path / "results", progress=seen.append)
    assert len(result.records) == 1 and seen == result.records
    record = result.records[0]
    assert record.success and record.seed == run_seed(2, 0) and record.model == "deep"
    assert result.successes == 1 and result.wall_seconds > 0
    markdown = result.files["markdown"].read_text()
    assert "Table I" in markdown and "Point Cloud: paper" in markdown
    row = next(line for line in markdown.splitlines() if line.startswith("| U shape"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells == ["U shape", f"{record.steps:.2f}", "3.00", "1/1", f"{record.planning_ms_per_step:.0f}"]
    with result.files["cells_csv"].open() as handle:
        (cell,) = list(csv.DictReader(handle))
    assert cell["task"] == "forward" and float(cell["paper_steps"]) == 3.0 and cell["success"] == "1/1"
    assert float(cell["mean_steps"]) == record.steps
    with result.files["runs_csv"].open() as handle:
        (run,) = list(csv.DictReader(handle))
    assert int(run["steps"]) == record.steps and run["reason"] == "success"
    payload = json.loads(result.files["json"].read_text())
    assert ReproduceConfig.from_dict(payload["config"]) == config and len(payload["runs"]) == 1


def _record(task: str, shape: str, model: str, run: int, success: bool, steps: int) -> RunRecord:
    return RunRecord(task, shape, model, run, run, success, "success" if success else "budget", steps, 0, 0,
                     0.01, 0.01, 0.1, 20.0 + run, 0.5)


def test_summary_and_markdown_follow_the_papers_layout() -> None:
    records = [_record("forward", "U", "deep", i, True, 3 + i) for i in range(2)]
    records += [_record("forward", "U", "baseline", 0, True, 2), _record("forward", "U", "baseline", 1, False, 30)]
    records += [_record("mine", "U", "deep", 0, True, 5)]
    cells = summarize(records)
    deep = next(c for c in cells if c.task == "forward" and c.model == "deep")
    assert (deep.successes, deep.runs, deep.mean_steps, deep.paper_steps) == (2, 2, 3.5, 3.0)
    assert deep.mean_planning_ms == pytest.approx(20.5)
    baseline = next(c for c in cells if c.model == "baseline")
    assert baseline.mean_steps == 2.0 and baseline.success_text == "1/2"  # steps over successful runs only
    mine = next(c for c in cells if c.task == "mine")
    assert math.isnan(mine.paper_steps)
    text = markdown_tables(cells, header="# header")
    assert text.startswith("# header")
    assert "| Shape | Baseline: steps | Baseline: paper | Baseline: success | Baseline: ms/step | Point Cloud: steps" \
        in text
    assert "| U shape | 2.00 | 3.00 | 1/2 | 20 | 3.50 | 3.00 | 2/2 | 20 |" in text
    assert "Steps taken to complete the task 'mine'" in text and "| U shape | 5.00 | - | 1/1 |" in text
    assert "forward / U shape / Baseline: only 1/2 runs reached the goal." in text
    assert "forward / U shape / Point Cloud: 3.50 steps on average, the paper needs 3.00." in text
    good = [CellSummary("rotate", "L", "deep", 5, 5, 4.0, 0.5, 20.0, PAPER_STEPS["rotate"]["L"]["deep"])]
    assert "- nowhere" in markdown_tables(good)


def test_config_validation_and_model_lookup() -> None:
    config = ReproduceConfig(tasks="rotate", shapes=("L", "M"), runs=2, run=RunConfig(max_push_length=0.05))
    assert config.tasks == ("rotate",)
    assert ReproduceConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ConfigError, match="twice"):
        ReproduceConfig(shapes=("U", "U"))
    with pytest.raises(ConfigError, match="runs"):
        ReproduceConfig(runs=0)
    model, label = load_dynamics("baseline", "L")
    assert label == "baseline-L" and model.shape.name == "L"
    with pytest.raises(CheckpointError, match="trained for shape 'L', not for 'U'"):
        load_dynamics(checkpoint="baseline-L", shape="U")
    with pytest.raises(CheckpointError, match="unknown pretrained model"):
        load_dynamics("shallow", "U")
