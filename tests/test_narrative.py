from lab.lessons import all_lessons
from lab.ui.narrative import to_html


def test_formulas_become_mathml_and_markdown_becomes_html():
    out = to_html("# Title\n\nThe update $Q_{\\ell+1}$ is\n\n$$\\theta = R + \\gamma \\max_u \\theta$$\n\n- **bold** item\n")
    assert "<h1>Title</h1>" in out and "<strong>bold</strong>" in out
    assert out.count("<math") == 2 and 'display="block"' in out
    assert "$" not in out and "\\gamma" not in out
    assert "<mi>&#x003B3;</mi>" in out  # γ as a MathML identifier


def test_every_lesson_narrative_renders_without_raw_latex():
    for lesson in all_lessons():
        out = to_html(lesson.narrative)
        assert "$" not in out and "\\frac" not in out and "\\max" not in out, lesson.id
        assert "<math" in out, lesson.id
