"""The progress bars of the long commands (replication.progress, drawn by tqdm)."""

import io

from replication.progress import CountBar, ProgressBar


def test_count_bar_ends_its_line_when_complete():
    s = io.StringIO()
    bar = CountBar("sweep q21", stream=s, width=10)
    for done in range(4):
        bar(done, 3)
    out = s.getvalue()
    assert out.startswith("\rsweep q21 [..........] 0/3 points") and out.endswith("\n")
    assert "[##########] 3/3 points" in out and out.count("\n") == 1


def test_progress_bar_ends_a_line_at_a_new_label():
    s = io.StringIO()
    bar = ProgressBar(stream=s, width=10)
    bar("designs", 0.0)
    bar("validation", 0.5)
    bar("validation", 1.0)
    lines = s.getvalue().split("\n")
    assert lines[0].endswith("0.0%") and "validation" in lines[1] and lines[1].endswith("100.0%") and lines[2] == ""
