"""The benchmark cases: generated scenes of the papers and the real models."""
from .registry import CASES, Case, CaseInstance, Skip, build_case, case_names, parse_spec, register  # noqa: F401
