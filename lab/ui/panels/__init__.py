"""GUI folders of a session: lesson text, controls, plots and readouts."""
