"""Plots of the service's answers, drawn with matplotlib's object API on the Agg canvas.

Each request draws its own :class:`matplotlib.figure.Figure`: no pyplot, no figure manager,
nothing shared between requests but matplotlib's font caches, which are per thread.
"""
