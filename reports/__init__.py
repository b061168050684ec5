"""Reports of a result: its files (``export``: series CSV, OBJ, VTU) and figures (``plots``,
matplotlib; ``plot_kinds`` names them without matplotlib). Plain data in, bytes or files out:
nothing here imports Taichi, the solver or the service, so the Python API, the CLI and the
API process all draw from the same code."""
