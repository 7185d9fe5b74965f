"""Figures and tables, shared by the studies and the report."""
