"""Wheel squeal under mode coupling: the model of Meehan, J. Sound Vib. 465 (2020) 115025.

Pure numpy/scipy; nothing here imports the web layer. Modules by physical topic:
:mod:`domain.creep`, :mod:`domain.rail`, :mod:`domain.coupling`, :mod:`domain.amplitude`,
:mod:`domain.prediction`, and the published parameter sets in :mod:`domain.parameters`.
"""
