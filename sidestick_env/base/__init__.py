"""The base layer: what every other layer may use, and the whole of what controllers use.

Units and names (:mod:`.units`), the assumed figures with their units and sources
(:mod:`.params`), the nominal linear model a controller designs on (:mod:`.linear`), the policy
protocol (:mod:`.policy`), the declared table of signals (:mod:`.signals`), plain-text tables
(:mod:`.tables`), files (:mod:`.files`), the packaged data (:mod:`.assets`) and the version
stamp (:mod:`.version`).

May import: the standard library, numpy and scipy (python-control only inside the functions
that return its objects). Never MuJoCo, gymnasium, rerun or matplotlib, and nothing else of
the package: ``import controllers`` stays light.
"""
