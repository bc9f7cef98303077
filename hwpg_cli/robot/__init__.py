"""Robot descriptions: robot files (``robots/*.toml``) → models the pipeline uses."""
