"""Allow ``python -m gcs_planner``."""

from gcs_planner.cli import main

raise SystemExit(main())
