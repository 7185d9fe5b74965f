"""The paper's reproduction: its experiments and the report ``make run`` writes."""
