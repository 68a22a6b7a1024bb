"""Study files: validated YAML mapping onto a System, run with checks, results and plots.

    from cosim.study import load_study, run_study
    outcome = run_study("studies/paper/7_2_guidance_tracking.yaml", "out/7_2")
    outcome.passed
"""

from cosim.study.loader import StudyError
from cosim.study.run import StudyOutcome, run_study
from cosim.study.schema import LoadedStudy, StudyConfig, load_study

__all__ = ["StudyError", "StudyOutcome", "run_study", "LoadedStudy", "StudyConfig", "load_study"]
