"""piezowing: nonlinear strain-based beams with piezoelectric harvesters, aerodynamics and gusts.

Quick start::

    import piezowing as pw
    ds = pw.run(pw.load_case("seed_wing_tip_sine"))

Importing the package has no side effects: it sets no environment variable and changes nothing
in its dependencies.
"""

__version__ = "0.1.0"

from .case import Case, CaseError, builtin_cases, load_case  # noqa: E402
from .api import run  # noqa: E402
from .solvers.common import SolverError  # noqa: E402

__all__ = ["Case", "CaseError", "SolverError", "builtin_cases", "load_case", "run", "__version__"]
