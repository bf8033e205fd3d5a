"""The report's findings on hand-made results (no LAMMPS): the caution that the default
twin's viscosity effect rests on the yield stress of its fluid (docs/engine.md section 7,
"What the yield stress changes in the study") appears exactly when the twin's runs were made
without the hydrostatic subtraction and the twin shows the paper's finding, and the report
reads each run's numerics from its run.json, not from the workflow's marker."""
import json

import pandas as pd

from dcmdt import report


def _result(fluid_effect: float, fluid_p: float) -> dict:
    anova = {"residual_df": 4.0, "residual_sum_sq": 0.07,
             "speed": {"effect": 0.1, "p": 0.5}, "fluid": {"effect": fluid_effect, "p": fluid_p},
             "fill": {"effect": 0.0, "p": 0.9}}
    level = {"mean_low": 1.0, "mean_high": 1.1}
    return {"anova": {"twin": anova, "measured": anova},
            "main_effects": {"twin": {f: level for f in ("speed", "fluid", "fill")},
                             "measured": {f: level for f in ("speed", "fluid", "fill")}},
            "uspii": [{"equivalent_rpm": 2.0, "twin_equivalent_rpm": 4.0}]}


CONDITIONS = pd.DataFrame({"speed": ["slow", "fast"], "peak_backflow_cm_s": [-0.2, -0.5],
                           "measured_peak_backflow_cm_s": [-0.2, -0.4]})


def _cautions(result: dict, yield_stress: bool) -> int:
    return sum("yield stress" in f for f in report._findings(result, CONDITIONS, yield_stress))


def test_caution_only_where_the_yield_stress_makes_the_papers_finding():
    assert _cautions(_result(-0.6, 0.003), yield_stress=True) == 1     # twin line only
    assert _cautions(_result(-0.6, 0.003), yield_stress=False) == 0    # subtraction on
    assert _cautions(_result(-0.6, 0.2), yield_stress=True) == 0       # not significant
    assert _cautions(_result(+0.6, 0.003), yield_stress=True) == 0     # raises the shear


def test_the_prescribed_wall_is_named_where_the_twin_without_yield_stress_differs():
    """The twin's finding differs from the paper's (here: speed significant besides the
    viscosity, as the quick study with the hydrostatic subtraction reads) and its fluid has no
    yield stress: the report says why its flow depends little on the viscosity, on the twin's
    line only; not where the twin agrees with the paper or its fluid holds a yield stress."""
    def said(result, yield_stress):
        return sum("prescribed displacement" in f
                   for f in report._findings(result, CONDITIONS, yield_stress))
    differs = _result(-0.09, 0.03)
    differs["anova"]["twin"]["speed"] = {"effect": 0.4, "p": 0.0001}
    assert said(differs, yield_stress=False) == 1
    assert said(differs, yield_stress=True) == 0
    assert said(_result(-0.6, 0.003), yield_stress=False) == 0          # as in the paper


def test_run_numerics_come_from_the_runs_json(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_text(json.dumps(
        {"parameters": {"numerics": {"kernel": "wendland", "hydrostatic_subtraction": True}}}))
    marker = {"run_dir": str(run), "status": "complete"}     # what the workflow's .done holds
    assert report._run_numerics(marker) == {"kernel": "wendland", "hydrostatic_subtraction": True}
