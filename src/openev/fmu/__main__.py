"""``python -m openev.fmu build|validate``."""

from .build import main

raise SystemExit(main())
