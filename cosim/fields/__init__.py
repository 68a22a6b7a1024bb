"""HPF guidance fields (paper section 2): workspaces, the BVP variants of eq 1-6,
fast solvers, the differentiable field block and the eq 2 gradient-flow path."""

from .block import Field, build_field, grid_field, load_field, parse_field_spec
from .errors import FieldError, FieldWarning
from .incremental import IncrementalInfo, add_obstacle
from .multigrid import SolveInfo, solve_multigrid
from .path import gradient_path, gradient_paths
from .plot import plot_field
from .problem import GridProblem, assemble
from .replan import Replanner
from .solvers import GridSolution, SolverSpec, build_problem, solve, solve_linear
from .workspace import Workspace, WorkspaceSpec

__all__ = [
    "Field", "FieldError", "FieldWarning", "GridProblem", "GridSolution", "IncrementalInfo", "SolveInfo", "SolverSpec",
    "Workspace", "WorkspaceSpec", "add_obstacle", "assemble", "build_field", "build_problem", "grid_field",
    "gradient_path", "gradient_paths", "load_field", "parse_field_spec", "plot_field", "solve",
    "solve_linear", "solve_multigrid",
]
