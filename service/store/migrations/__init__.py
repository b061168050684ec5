"""Alembic's script directory of the store (``env.py`` and ``versions/``); see ``..migrate``."""
