# CGAL baselines: placeholder.
