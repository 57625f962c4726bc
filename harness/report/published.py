"""The published tables of Sheng et al. 2018 and Barki et al. 2015, and how our cases and
evaluators correspond to their rows and columns.

The CSVs in ``published/`` beside this module are copies of the project's transcriptions
(``shared/papers/published``); ``sheng2018_memory_text.csv`` transcribes the memory claims
of Sheng et al. §7.3, which has no table.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import pandas as pd

__all__ = ["PAPERS", "published_table", "SHENG_SYSTEMS", "BARKI_SYSTEMS",
           "SHENG_COUNTERPARTS", "BARKI_COUNTERPARTS", "sheng_scene_of", "model_key",
           "barki_pair_row", "barki_operand_row", "paper_value", "PaperValue",
           "TOPOLOGY_ROWS", "topology_row_of"]

PUBLISHED_DIR = Path(__file__).with_name("published")


@dataclass(frozen=True)
class Paper:
    key: str
    citation: str
    hardware: str
    time_limit_s: float | None = None


PAPERS = {
    "sheng2018": Paper("sheng2018", "Sheng et al. 2018 (Graphical Models 97)",
                       "Intel i5-4200D at 1.5 GHz, 8 GB RAM", time_limit_s=2000.0),
    "barki2015": Paper("barki2015", "Barki et al. 2015 (Comput. Math. Appl. 70)",
                       "Intel Core i7 at 3.4 GHz, 16 GB RAM"),
    "quickcsg2017": Paper("quickcsg2017", "Douze, Franco, Raffin, QuickCSG (arXiv 1706.01558)",
                          "Intel i5 CPU 750 at 2.7 GHz (4 cores), 4 GB RAM, unless a row says "
                          "otherwise"),
}

# Column of a published table -> the system's name as the paper prints it.
SHENG_SYSTEMS = {
    "cgal_nef": "CGAL Nef", "maya": "Maya", "campen_kobbelt": "Campen–Kobbelt",
    "feito": "Feito", "quickcsg": "QuickCSG", "libigl": "LibiGL", "ours": "Sheng (ours)",
}
BARKI_SYSTEMS = {"ours": "Barki (ours)", "maya": "Maya", "nef": "CGAL Nef", "pgbt": "PGBT"}

# Our evaluator -> the published system it corresponds to. Sheng's LibiGL column is Zhou
# et al.'s non-incremental mesh arrangements, i.e. our libigl-nary; "ours" of Sheng is the
# method ncsg implements.
SHENG_COUNTERPARTS = {"ncsg": "ours", "libigl-nary": "libigl", "cgal-nef": "cgal_nef"}
# Barki's "ours" is their own exact method (not distributed); the exact evaluator under test
# here, ncsg, takes its place in the ratios, which the tables say.
BARKI_COUNTERPARTS = {"ncsg": "ours", "cgal-nef": "nef"}


@lru_cache(maxsize=None)
def published_table(name: str) -> pd.DataFrame:
    """A published table as text cells, exactly as transcribed (``keep_default_na=False``).

    Parameters
    ----------
    name : str
        File stem, e.g. ``"sheng2018_table1"``.
    """
    return pd.read_csv(PUBLISHED_DIR / f"{name}.csv", dtype=str, keep_default_na=False)


@dataclass(frozen=True)
class PaperValue:
    """A published cell: a number, a lower bound (TLE: over the time limit) or a mark."""
    text: str
    value: float | None = None
    lower_bound: float | None = None


def paper_value(text: str, time_limit_s: float | None = None) -> PaperValue:
    """Read a published cell (``"57.9"``, ``"TLE"``, ``"NO*"``, ``""``)."""
    t = str(text).strip()
    try:
        return PaperValue(t, value=float(t))
    except ValueError:
        pass
    if t.upper() == "TLE" and time_limit_s:
        return PaperValue(t, lower_bound=time_limit_s)
    return PaperValue(t)


# ---------------------------------------------------------------------------------------
# Which of our cases is which published row


def _tokens(case: str, params: dict[str, Any]) -> list[str]:
    words = re.split(r"[^a-z0-9]+", str(case).lower())
    for v in (params or {}).values():
        if isinstance(v, str):
            words += re.split(r"[^a-z0-9]+", v.lower())
    return [w for w in words if w]


def _has(tokens: list[str], *prefixes: str) -> bool:
    return all(any(t.startswith(p) for t in tokens) for p in prefixes)


def _count(tokens: list[str], prefix: str) -> int:
    return sum(t.startswith(prefix) for t in tokens)


def _n(params: dict[str, Any]) -> Any:
    return (params or {}).get("n")


# Sheng Table 1 example -> predicate on (case name, params, tokens). Generated scenes match by
# case name and size; scenes of real models by the model names in the case name or params.
_SHENG_SCENES: list[tuple[str, Callable[[str, dict, list[str]], bool]]] = [
    ("Ring", lambda c, p, t: c == "ring_spheres" and _n(p) == 200),
    ("Ring ∩ Spheres (800 times)", lambda c, p, t: c == "ring_spheres" and _n(p) == 800),
    ("Armadillo ∪ 6 Spoons", lambda c, p, t: _has(t, "armadillo", "spoon")),
    ("Head − Cuboid + LeftBrain + RightBrain", lambda c, p, t: _has(t, "head") and
     (_has(t, "brain") or _has(t, "cuboid"))),
    ("BigCylinder − 28 SmallCylinder", lambda c, p, t: "cylinder" in c and _n(p) in (None, 28)),
    ("Man ∪ Horse", lambda c, p, t: "man" in t and _has(t, "horse")),
    ("Dragon − Bunny", lambda c, p, t: _has(t, "dragon", "bunny")),
    ("Palate ∪ Mandible ∪ 20Teeth", lambda c, p, t: _has(t, "palate") or _has(t, "teeth")),
    ("Buddha ∩ Buddha", lambda c, p, t: _count(t, "buddha") >= 2 or
     (_has(t, "buddha") and c == "equivalent")),
    ("Buddha ∪ Lion", lambda c, p, t: _has(t, "buddha", "lion")),
]


def sheng_scene_of(case: str, params: dict[str, Any]) -> str | None:
    """The Sheng et al. Table 1 example a case reproduces, or None."""
    tokens = _tokens(case, params)
    for example, matches in _SHENG_SCENES:
        if matches(case, params or {}, tokens):
            return example
    return None


_MODEL_ALIASES = {"dinausor": "dinosaur"}


def model_key(name: str) -> str:
    """A model's name as a key: ``"Dinausor40kf"`` and ``"dinosaur"`` -> ``"dinosaur"``."""
    key = re.sub(r"[^a-z0-9]", "", str(name).lower())
    key = re.sub(r"\d+kf$", "", key)
    return _MODEL_ALIASES.get(key, key)


def barki_pair_row(a: Any, b: Any, table: str = "barki2015_table1") -> int | None:
    """Index of the row of a Barki pair table (Tables 1, 4) for operands ``a``, ``b``."""
    if a is None or b is None:
        return None
    want = {model_key(a), model_key(b)}
    for i, row in published_table(table).iterrows():
        if {model_key(row["p"]), model_key(row["q"])} == want:
            return int(i)
    return None


def barki_operand_row(model: Any) -> int | None:
    """Index of the row of Barki Table 2 (equivalent operands) for ``model``."""
    if model is None:
        return None
    for i, row in published_table("barki2015_table2").iterrows():
        if model_key(row["operand"]) == model_key(model):
            return int(i)
    return None


# ---------------------------------------------------------------------------------------
# Barki Table 5: topology rows, and which test families and cases give evidence for them

TOPOLOGY_ROWS = {
    "non_manifoldness": "Non-manifoldness",
    "unboundedness": "Unboundedness",
    "intra_mesh_disjointness": "Intra-mesh disjointness",
    "inter_mesh_disjointness": "Inter-mesh disjointness",
    "equivalence": "Equivalence",
    "complementarity": "Complementarity",
    "combinatorial_opening": "Combinatorial opening",
    "degenerate_facets": "Degenerate facets",
}
_TOPOLOGY_ALIASES = {
    "non_manifold": "non_manifoldness", "nonmanifold": "non_manifoldness",
    "cube_grid": "non_manifoldness",
    "unbounded": "unboundedness",
    "intra_mesh_disjoint": "intra_mesh_disjointness",
    "inter_mesh_disjoint": "inter_mesh_disjointness", "disjoint": "inter_mesh_disjointness",
    "equivalent": "equivalence",
    "complementary": "complementarity", "complement": "complementarity",
    "combinatorially_open": "combinatorial_opening", "open": "combinatorial_opening",
    "degenerate": "degenerate_facets",
}


def topology_row_of(name: Any) -> str | None:
    """The Barki Table 5 row an identity family or a run case gives evidence for, or None."""
    if name is None:
        return None
    key = str(name).lower()
    if key in TOPOLOGY_ROWS:
        return key
    return _TOPOLOGY_ALIASES.get(key)
