"""Wheel squeal under mode coupling: the model of Meehan, J. Sound Vib. 465 (2020) 115025.

numpy, scipy and numba only; nothing here imports the web layer. Modules by physical topic:
:mod:`domain.batch` (the batch of cases), :mod:`domain.creep`, :mod:`domain.rail`,
:mod:`domain.coupling`, :mod:`domain.amplitude`, :mod:`domain.prediction`,
:mod:`domain.stability`, :mod:`domain.equations_of_motion` and :mod:`domain.simulation`, and
the published parameter sets in :mod:`domain.parameters`. The equations are written out in
docs/MODEL.md.
"""
