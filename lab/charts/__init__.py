"""Charts as SVG text (`svg.Chart`, `svg.Line`, …): drawn by the page (lab/ui/plots.py), the sweep's and the
grader's reports alike; nothing of viser, of runs or of files."""
