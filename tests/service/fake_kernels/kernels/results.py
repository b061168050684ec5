"""The real ``kernels/results.py`` containers (plain NumPy), loaded from the repository."""

from pathlib import Path

_SOURCE = Path(__file__).resolve().parents[4] / "kernels" / "results.py"
exec(compile(_SOURCE.read_text(), str(_SOURCE), "exec"))  # noqa: S102 - same source, no copy
