"""Every paper study of section 7, run end to end, asserting each check's verdict and its
measured value.

Studies whose figures the README quotes (``FULL``) run at full length, so that a README
number is a tested number; the others run in quick mode (the study's shortened stop
time); three studies (``WRITE``) also write their results, plots and paper-numbered
figures, which the test looks for (the plots cost five times the runs). Checks where our simulation does not reproduce the paper's claim are listed in
``KNOWN_FAILURES`` with what we found (the study's description says the same); they are
asserted to fail, so a change that makes one pass (or a passing one fail) is noticed.

Every check's measured value is pinned in ``paper_study_values.json`` (regenerate with
``python tests/system/test_paper_studies.py`` after a deliberate change, and say why in the
commit). The runs are deterministic (fixed-step RK4 in one compiled function, seeded
noise), so values reproduce to rounding; the tolerance of each measurement type is set by
how rounding can move it (:func:`tolerance`).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.study import schema as S
from cosim.study.checks import arc_length, xy
from cosim.study.run import StudyOutcome, run_study

STUDIES = Path(__file__).resolve().parents[2] / "studies" / "paper"
VALUES = Path(__file__).with_name("paper_study_values.json")

EXPECTED = ["7_1_tuning", "7_2_guidance_tracking", "7_3_robustness_kinematic", "7_4_cost_map",
            "7_5_kinematic_controller_dynamic_robot", "7_6_dynamic_omni_damping", "7_7_directional_damping",
            "7_8_antipodal_start", "7_9_robustness_dynamic", "7_10_cluttered", "7_11_two_robots"]
WRITE = {"7_2_guidance_tracking", "7_3_robustness_kinematic", "7_10_cluttered"}  # outputs written and looked at
FULL = {"7_1_tuning", "7_3_robustness_kinematic", "7_4_cost_map", "7_7_directional_damping", "7_8_antipodal_start",
        "7_9_robustness_dynamic", "7_10_cluttered"}  # the README quotes their figures

KNOWN_FAILURES: dict[str, dict[str, str]] = {
    "7_1_tuning": {
        "K1=1 x without overshoot": "about 1 cm of overshoot past the target (regularized log field)",
        "K1=1 y without overshoot": "about 1 cm of overshoot past the target",
        "K1=4 reaches the target": "still circling 5 cm from the target at t = 8 s",
        "quadratic field, K1=4 spirals around the target": "the quadratic attractor only overshoots: 1.8 rad",
        "K1=1 does not spin at the target": "the sink's orbit: K1 k = K1 / eps^2 = 100 > K2 = 4 near X_T (README)",
        "eq 15 as printed does not spin at the target": "the same orbit with eq 15 as printed",
        "quadratic field, eq 15 as printed does not chatter at the target": "phi chatters where |g| ~ eps",
        "Xi non-increasing (eq 23), K1=1": "eq 24 drops d/dt arg(-grad V); Xi rises near the target",
        "Xi non-increasing (eq 23), K1=4": "eq 24 drops d/dt arg(-grad V); Xi rises near the target",
    },
    "7_3_robustness_kinematic": {
        "noise+saturation transient marginally affected": "phi capped at 0.5 rad: y swings to 0.83 m",
        "noise+saturation phi rate without chatter": "the commanded steering passes the noise in theta on",
},
    "7_6_dynamic_omni_damping": {
        "speed converges to the field's": "omni damping settles at v = K1/(K1+KD1) = 1/3 of the field's speed",
        "Xi non-increasing (eq 51)": "rises after the start: eq 53 drops d/dt arg(-grad V)"},
    "7_7_directional_damping": {
        "about 3x faster at a 10 % settling tolerance": "2.38",
        "about 3x faster at a 1 % settling tolerance": "2.26",
        "about 3x faster at a 0.1 % settling tolerance": "1.65: asymptotically omni decays faster",
        "Xi non-increasing (eq 51)": "rises after the start: eq 53 drops d/dt arg(-grad V)"},
    "7_9_robustness_dynamic": {
        "90 % saturation comparable": "converges 3.6x slower than the reference",
        "noise, T_R rate without chatter": "the command passes the noise in v, omega on",
        "noise, T_L rate without chatter": "the command passes the noise in v, omega on",
    },
    "7_10_cluttered": {
        "saturated (C = 0.002) reaches the target": "0.003 N m cannot move the 1 kg robot 40 m in 80-100 s",
        "saturated path almost coincides with the HPF path": "the saturated robot cannot turn in time",
        "saturated never inside an obstacle": "C = 0.002: it cannot turn in time and drifts into an obstacle",
        "eq 19 as printed comes to rest (eq 57)": "eq 19's K2 delta theta spins the robot at the target",
    },
}


def _run(study: str, out: Path | None) -> StudyOutcome:
    return run_study(STUDIES / f"{study}.yaml", out, quick=study not in FULL)


def tolerance(check: S.CheckSpec, outcome: StudyOutcome, value: float) -> float:
    """How far rounding (another libm, compiler or BLAS) can move a pinned value.

    Continuous measures move with the state, by a relative 1e-6 at most (the loops are
    contracting or run for a few hundred time constants), with a floor of 1e-11 for values
    that are themselves rounding (a converged band of 1e-15). Measures that read the
    sample grid jump by one sample: settling and sign times by one step, counts by one."""
    m = check.measure
    cont = 1e-6 * abs(value) + 1e-11
    if isinstance(m, S.Ratio):
        num, den = (outcome.metrics[v][m.metric] for v in (m.numerator, m.denominator))
        step = max(r.frame["time"].diff().max() for r in outcome.runs.values())
        return cont + (abs(value) * step * (1 / abs(num) + 1 / abs(den)) if math.isfinite(value) and num and den else 0)
    run = outcome.runs[m.variant]
    t = run.frame["time"].to_numpy()
    if isinstance(m, (S.SettlingTime, S.SignTime)):
        return cont + float(np.max(np.diff(t)))
    if isinstance(m, S.SignChanges):
        return cont + 1.0 / (min(t[-1], m.until or math.inf) - max(t[0], m.after))
    if isinstance(m, S.PathCurvature) and m.statistic == "sign_changes":
        return cont + 1.0 / max(arc_length(xy(run.frame, m.robot)), m.spacing)
    if isinstance(m, S.ObstacleSamples):
        return 1.0
    return cont


def test_one_study_per_example():  # *_sweep.yaml are sweeps over these studies (cosim sweep)
    assert sorted(p.stem for p in STUDIES.glob("*.yaml") if not p.stem.endswith("_sweep")) == sorted(EXPECTED)


def test_every_check_is_pinned():
    pinned = json.loads(VALUES.read_text())
    for study in EXPECTED:
        names = [c.name for c in S.load_study(STUDIES / f"{study}.yaml").config.checks]
        assert sorted(pinned[study]) == sorted(names), f"{study}: pin every check (and only those)"


@pytest.mark.slow
@pytest.mark.parametrize("study", EXPECTED)
def test_paper_study(study, tmp_path):
    out = tmp_path / study if study in WRITE else None  # plots cost 5x the runs: written for three studies
    outcome = _run(study, out)
    known = KNOWN_FAILURES.get(study, {})
    names = [c.name for c in outcome.checks]
    assert set(known) <= set(names), f"KNOWN_FAILURES names checks that {study} does not have"
    assert len(names) >= 3, "every study checks its claims"
    wrong = [f"{c.name}: measured {c.measured:.4g}, bound {c.bound}, "
             f"{'passed' if c.passed else 'failed'} (expected {'failure: ' + known[c.name] if c.name in known else 'pass'})"
             for c in outcome.checks if c.passed == (c.name in known)]
    assert not wrong, f"{study}:\n" + "\n".join(wrong)
    pinned = json.loads(VALUES.read_text())[study]
    specs = {c.name: c for c in S.load_study(STUDIES / f"{study}.yaml").config.checks}
    moved = []
    for c in outcome.checks:
        want = float(pinned[c.name])
        if math.isinf(want) or math.isnan(want):
            ok = (math.isnan(want) and math.isnan(c.measured)) or c.measured == want
        else:
            ok = abs(c.measured - want) <= tolerance(specs[c.name], outcome, want)
        if not ok:
            moved.append(f"{c.name}: measured {c.measured!r}, pinned {want!r}")
    assert not moved, f"{study} ({'full' if study in FULL else 'quick'} run):\n" + "\n".join(moved)
    if out is None:
        return
    summary = json.loads((out / "summary.json").read_text())
    assert [c["name"] for c in summary["checks"]] == names and summary["passed"] == (not known)
    assert (out / "results.parquet").exists() and (out / "trajectory.png").exists()
    figures = S.load_study(STUDIES / f"{study}.yaml").config.outputs.figures
    assert summary.get("figures", []) == [f"{n}.png" for n in sorted(figures, key=lambda n: int(n.split("_")[1]))]
    assert all((out / f"{n}.png").exists() for n in figures)


def _pin_all() -> None:
    """Rewrite paper_study_values.json from fresh runs (full or quick as the test runs them)."""
    values = {}
    for study in EXPECTED:
        outcome = _run(study, None)
        values[study] = {c.name: (c.measured if math.isfinite(c.measured) else str(c.measured)) for c in outcome.checks}
        print(study, "pinned", len(values[study]), file=sys.stderr)
    VALUES.write_text(json.dumps(values, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    _pin_all()


def test_readme_table_counts_match_the_pinned_checks():
    """The README's study table says `passing / total` for each study: total = the pinned checks,
    passing = total minus the known failures (so a change of verdict must update the table)."""
    import re

    readme = (STUDIES.parents[1] / "README.md").read_text(encoding="utf-8")
    pinned = json.loads(VALUES.read_text())
    for study in EXPECTED:
        m = re.search(r"\| `%s` \|(?:[^|]*\|)? (\d+) / (\d+) \|" % study, readme)
        assert m, f"README.md has no table row for {study}"
        total = len(pinned[study])
        assert (int(m.group(1)), int(m.group(2))) == (total - len(KNOWN_FAILURES.get(study, {})), total), study
