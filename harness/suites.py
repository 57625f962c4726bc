"""The benchmark suites `make bench` runs: the default (minutes on a 2-core laptop), the
papers' scale (`make bench FULL=1`), and the performance suite of issue #16 (`make perf`)."""
from __future__ import annotations

from dataclasses import dataclass

from .corpora import THINGICSG_PREFIX, thingicsg_dir

__all__ = ["Suite", "SUITES", "QUICKCSG_CASES", "thingicsg_programs", "PERF_RING_CASES",
           "PERF_EVALUATORS"]

# The QuickCSG paper's benchmark scenes as the thingiCSG collection holds them.
QUICKCSG_CASES = tuple(f"csg:file={THINGICSG_PREFIX}QuickCSG/{p}" for p in (
    "T1/T1.csg", "Sprocket/sprocket.csg", "knots42/H.csg", "knots42/H0.csg",
    "Organic/organic.csg", "Organic/dragon.csg")) + (
    f"scad:file={THINGICSG_PREFIX}QuickCSG/TwoCylinders/two_cylinders_1.scad",)
SPROCKET = QUICKCSG_CASES[1]
# One small OpenSCAD program for the default suite: 3 primitives, coplanar faces.
SMALL_SCAD = f"scad:file={THINGICSG_PREFIX}Basic/three_cubes.scad"
# The default suite's scenes every evaluator runs: small enough for the slow exact ones.
SMALL_SCENES = ("ring_spheres:n=25", "cube_sphere_sphere", "equivalent:model=spot,op=intersection",
                SMALL_SCAD)
# Coplanar CAD programs of thingiCSG for the perf suite: boxes on a shared base plane
# (20x20), gears cut from discs with faces in their caps (nasty_gear_2), OpenSCAD's CSG
# demo and example002 (boxes and cylinders sharing planes), and example024, a Menger sponge
# turned by a rotation after it was built (faces that shared planes nearly coplanar).
PERF_SCAD = tuple(f"scad:file={THINGICSG_PREFIX}{p}" for p in (
    "Basic/20x20.scad", "Basic/nasty_gear_2.scad", "OpenSCAD/CSG.scad",
    "OpenSCAD/example002.scad", "OpenSCAD/example024.scad"))
# Ring n=100..800, step 100: the points of the perf suite's fitted slope.
PERF_RING_CASES = tuple(f"ring_spheres:n={n}" for n in range(100, 801, 100))
# ncsg on all CPUs, ncsg on one thread (the 1-vs-2-thread figures), and the target.
PERF_EVALUATORS = ("ncsg", "ncsg-1t", "manifold3d")
# The scenes of the default suite as issue #16 measured them (the default suite is lighter
# since): kept here so that the perf targets stay about the same scenes.
ISSUE16_DEFAULT_CASES = (
    "ring_spheres:n=25", "ring_spheres:n=50", "bigcylinder:n=28", "cube_sphere_sphere",
    "pair:a=cheburashka,b=fandisk,op=union", "equivalent:model=spot,op=intersection",
    SMALL_SCAD)


def thingicsg_programs() -> tuple[str, ...]:
    """``scad:`` specs of every program of the thingiCSG folder (not the ``lib/`` and
    ``MCAD/`` files others include). A missing folder gives one spec, which is skipped with
    the reason when run."""
    root = thingicsg_dir()
    if not root.is_dir():
        return (f"scad:file={THINGICSG_PREFIX}",)
    found = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.scad")
                   if not {"lib", "MCAD"} & set(p.relative_to(root).parts[:-1]))
    return tuple(f"scad:file={THINGICSG_PREFIX}{p}" for p in found)


@dataclass(frozen=True)
class Suite:
    cases: tuple[str, ...]
    repeat: int
    timeout_s: float          # per run: keeps CGAL Nef from eating the budget
    mem_limit_mb: float
    description: str
    repeat_budget_s: float | None = None  # see RunSettings.repeat_budget_s
    #: the evaluators run when none is named on the command line (None: all of them)
    evaluators: tuple[str, ...] | None = None
    #: compare each ok run with an exact reference (``--no-reference`` turns it off anyway)
    reference: bool = True
    #: evaluators too slow for every case, each group with the cases it runs on:
    #: ``((evaluators, cases), ...)``; the suite's other evaluators run every case
    restricted: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...] = ()

    def plan(self, evaluators: list[str] | None = None) -> list[tuple[list[str], list[str]]]:
        """The ``(cases, evaluators)`` sweeps that run the suite, one after the other into
        one results file. Evaluators named on the command line run every case."""
        if evaluators:
            return [(list(self.cases), list(evaluators))]
        named = list(self.evaluators or ("all",))
        if not self.restricted:
            return [(list(self.cases), named)]
        if named == ["all"]:
            from .registry import evaluator_names
            named = evaluator_names()
        slow = {e for group, _ in self.restricted for e in group}
        plan = [(list(self.cases), [e for e in named if e not in slow])]
        for group, few in self.restricted:
            unknown = set(few) - set(self.cases)
            if unknown:
                raise ValueError(f"restricted cases not in the suite: {sorted(unknown)}")
            plan.append((list(few), list(group)))
        return plan


SUITES = {
    "default": Suite(
        cases=(
            "ring_spheres:n=25", "ring_spheres:n=50", "ring_spheres:n=100",
            "bigcylinder:n=28",
            "cube_sphere_sphere",
            "pair:a=cheburashka,b=fandisk,op=union",
            "equivalent:model=spot,op=intersection",
            SPROCKET, SMALL_SCAD,
        ),
        repeat=3, timeout_s=60.0, mem_limit_mb=8000.0, repeat_budget_s=20.0,
        evaluators=("ncsg", "manifold3d", "libigl", "libigl-nary", "cgal-nef", "cgal-corefine",
                    "kigumi", "meshlib", "trueform", "openscad"),
        # Every evaluator runs, but not on every scene, so that the suite stays minutes long
        # (the full and perf suites time them everywhere): binary libigl, libigl-nary and
        # CGAL Nef take over a minute each on ring n=100, the BigCylinder or Sprocket; CGAL
        # corefinement and kigumi (a pair at a time) 5-15 s a run there; openscad's own CGAL
        # Nef render minutes on the ring scenes. The reference of a scene none of the exact
        # evaluators ran is still computed, once.
        restricted=(
            (("libigl", "libigl-nary", "cgal-nef"), SMALL_SCENES),
            (("cgal-corefine", "kigumi"),
             SMALL_SCENES + ("ring_spheres:n=50", "pair:a=cheburashka,b=fandisk,op=union")),
            (("openscad",), (SMALL_SCAD,)),
        ),
        description="Sheng's scenes at laptop scale, one real-model pair, one equivalent pair, "
                    "QuickCSG's Sprocket, one small OpenSCAD program; the slow exact "
                    "evaluators on the small scenes only"),
    "full": Suite(
        cases=tuple(f"ring_spheres:n={n}" for n in range(100, 801, 100)) + (
            "bigcylinder:n=28", "cube_sphere_sphere",
            "pair:a=cheburashka,b=fandisk,op=union", "pair:a=cheburashka,b=fandisk,op=intersection",
            "pair:a=homer,b=spot,op=union", "pair:a=homer,b=spot,op=intersection",
            # the ~100K-face pair of the performance targets, from two clean models
            "pair:a=cheburashka,b=fandisk,op=union,subdiv=1",
            "equivalent:model=cheburashka,op=intersection,subdiv=1",
            # horse and cow self-intersect: winding-number solids for ncsg and libigl-nary,
            # refused by the others (recorded to show what each evaluator does with that)
            "pair:a=horse,b=cow,op=union",
        ) + tuple(f"equivalent:model={m},op=intersection"
                  for m in ("spot", "homer", "fandisk", "cheburashka", "cow", "horse"))
        + QUICKCSG_CASES + thingicsg_programs(),
        repeat=3, timeout_s=2000.0, mem_limit_mb=16000.0,
        description="the papers' scale: Ring with 100..800 spheres, TLE at 2,000 s as in Sheng "
                    "et al.; the QuickCSG scenes and the thingiCSG programs"),
    "barki-table2": Suite(
        cases=tuple(f"equivalent:model={m},op=intersection"
                    for m in ("spot", "homer", "fandisk", "cheburashka", "horse", "cow",
                              "stanford-bunny")),
        repeat=3, timeout_s=600.0, mem_limit_mb=16000.0, repeat_budget_s=120.0,
        description="Barki Table 2: P ∩ P for every real model (P and its triangles in another "
                    "order: two primitives for every evaluator); each output checked against "
                    "P triangle for triangle"),
    "quickcsg": Suite(
        cases=QUICKCSG_CASES, repeat=3, timeout_s=600.0, mem_limit_mb=16000.0,
        repeat_budget_s=120.0,
        description="QuickCSG's benchmark scenes (thingiCSG): T1, Sprocket, knots42 H and H0, "
                    "Organic organic and dragon, TwoCylinders"),
    "thingicsg": Suite(
        cases=thingicsg_programs(), repeat=1, timeout_s=120.0, mem_limit_mb=8000.0,
        description="every OpenSCAD program of the thingiCSG folder ($CSGBENCH_THINGICSG); "
                    "programs whose object is a single leaf are skipped with the reason"),
    "perf": Suite(
        cases=ISSUE16_DEFAULT_CASES + PERF_RING_CASES + (
            # the ~100K-face real-model pair of the targets (two clean models, subdivided)
            "pair:a=cheburashka,b=fandisk,op=union,subdiv=1",
        ) + QUICKCSG_CASES[:6] + (
            "gear:teeth=40", "menger:level=2", "sphere_union:n=216", "scan_cuts:subdiv=2",
            "box_spheres:n=200",
        ) + PERF_SCAD,
        repeat=5, timeout_s=60.0, mem_limit_mb=8000.0, evaluators=PERF_EVALUATORS,
        # the suite times; correctness is the other suites' and the identity sweeps' job,
        # and an exact reference of ring n=800 alone would take longer than the suite
        reference=False,
        description="issue #16: ncsg against manifold3d, median of 5, on the default scenes, "
                    "ring n=100..800, the ~100K-face pair, the QuickCSG scenes, a gear, a "
                    "Menger sponge, 216 overlapping spheres, a scan with cuts, a box minus "
                    "200 spheres and coplanar OpenSCAD programs; ncsg-1t gives the 1-thread "
                    "figures; a run over 60 s is TLE"),
}
