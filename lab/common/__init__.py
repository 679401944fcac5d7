"""What every layer may use and none of the lab: names, bounded text, colours, files, signals and the settings base."""
