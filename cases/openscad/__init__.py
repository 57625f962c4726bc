"""The OpenSCAD front end: the case kinds ``csg:`` and ``scad:`` (:mod:`.kinds`), our parser of
the flattened CSG format (:mod:`.parse`), OpenSCAD 2021.01's tessellation of its primitives
(:mod:`.tessellate`), mesh imports (:mod:`.meshes`), the tree conversion (:mod:`.convert`)
and the ``openscad`` command line for what we do not read ourselves (:mod:`.render`)."""
