"""Boolean-identity sweeps (Barki et al. 2015 §8.2, Table 3): ``csgbench identities``.

Both sides of each of the 16 laws (:mod:`.laws`) are evaluated, over operands drawn from
named families (:mod:`.operands`), by each evaluator in isolated workers; the verdict
(:mod:`.verdict`) says whether the two results denote the same regularized set. Sweeps,
records, resume and failure folders are in :mod:`.sweep`; pass-rate matrices and the Table 5
topology table in :mod:`.summary`; the subcommand in :mod:`.cli`.
"""
from .laws import LAWS, law_ids, select_laws  # noqa: F401
from csgbench.cases.operands import FAMILIES, family_names, select_families  # noqa: F401
