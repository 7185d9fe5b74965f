"""Scenarios: the TOML format (schema, loading, families) and running one; the built-in files."""
