"""Grading: assignments (lab/assignments/NN-slug.toml + .md), submissions checked in a sandbox, rubrics read from
the recordings, and `lab grade`. Each module has one job:

- assignment.py: the assignment files, validated as lessons are;
- evidence.py: what a recorded run shows (summary.json and the .rrd read back with Rerun's reader);
- rubric.py: the checks, small pure functions of the evidence;
- sandbox.py: student code in a separate, confined process, called over a pipe;
- plugins.py: the functions a code task may replace, their reference and their fixed cases;
- grade.py: a class's submissions → grades.csv, grades.json, feedback.md, report.html.
"""
