"""A run: steppable by the CLI and the page, its progress on a terminal, its recording (the only module that imports rerun)."""
