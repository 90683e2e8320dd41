"""The factory-floor scenario files (``*.toml``), shipped as package data."""
