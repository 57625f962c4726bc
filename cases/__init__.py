"""The benchmark cases: generated scenes of the papers and the real models."""
from .registry import CASES, Case, CaseInstance, Skip, build_case, built, case, case_names, parse_spec  # noqa: F401
from . import (  # noqa: F401,E402  (importing a case module registers its cases)
    ring_spheres, bigcylinder, cube_sphere_sphere, equivalent, complementary, pair, files,
    cube_grid, degenerate, gear, menger, sphere_union, box_spheres, scan_cuts,
)
from .openscad import kinds as _openscad_kinds  # noqa: F401,E402
