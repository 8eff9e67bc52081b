"""Fixtures shared across test modules."""

pytest_plugins = ("link_fixtures",)
