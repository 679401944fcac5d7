"""What a run is asked for: the algorithms' registry, the config (pydantic) with its budget, a lesson's published sources."""
