"""Developer tools run from the repository root: the DOP853 kernel generator
(``python tools/gen_dop853_kernel.py``) and the paper's figures
(``python -m tools.paper_figures``). Not part of the installed package."""
