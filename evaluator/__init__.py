"""ncsg: our exact, non-incremental CSG evaluator (Sheng et al. 2018, made exact).

The C++ core is in ``evaluator/src`` and is built into the extension ``csgbench.evaluator._ncsg``
(``make build``); :mod:`csgbench.evaluator.adapter` wraps it as the harness evaluator ``"ncsg"``.
"""
