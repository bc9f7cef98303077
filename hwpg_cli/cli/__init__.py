"""The ``hwpg`` command line (click)."""
