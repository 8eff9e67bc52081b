"""Fixtures shared across test modules."""

import pytest

pytest_plugins = ("link_fixtures",)


@pytest.fixture(autouse=True)
def _backups_in_tmp(tmp_path_factory, monkeypatch):
    """Vehicle-mission backups (``out/`` of the working directory by default) go to a
    temporary folder, never into the checkout."""
    import gcs_planner.link.backup as backup

    monkeypatch.setattr(backup, "BACKUP_FOLDER", tmp_path_factory.mktemp("backups") / "out")
