"""Generated documentation stays in step with the code."""

import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_parameter_reference_is_up_to_date():
    render = runpy.run_path(str(ROOT / "scripts" / "param_table.py"))["render"]
    assert (ROOT / "docs" / "parameters.md").read_text() == render(), (
        "docs/parameters.md is stale: run `python scripts/param_table.py > docs/parameters.md`"
    )


def test_packaged_default_parameter_file_loads_to_the_defaults():
    from kite_gu.core.params import SystemParams, load_params

    assert load_params(ROOT / "ros2_ws" / "src" / "kite_gu" / "config" / "system.yaml") == (
        SystemParams()
    )


def test_the_optimization_doc_lists_the_decision_variables_as_the_code_has_them():
    from kite_gu.optimize.variables import table

    assert table() in (ROOT / "docs" / "optimization.md").read_text(), (
        "docs/optimization.md: the variables table is stale; paste "
        "`python -c 'from kite_gu.optimize.variables import table; print(table())'`"
    )
