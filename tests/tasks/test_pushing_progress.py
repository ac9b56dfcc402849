"""Console progress of a pushing run: homotopy steps named by attempt, the closed-loop bar."""

import io

from tasks.pushing.progress import ClosedLoopBar, homotopy_line, homotopy_printer


def entry(step, planned=9):
    return {"step": step, "steps_planned": planned, "delta": 1e-4, "status": "solved",
            "iterations": 12, "residual": 3e-7, "time_s": 0.25}  # fmt: skip


def test_steps_beyond_the_schedule_never_print_as_ten_of_nine():
    assert "homotopy step  3/9:" in homotopy_line(entry(3))
    line = homotopy_line(entry(10))
    assert "step 10 (9 planned)" in line and "10/9" not in line


def test_the_printer_names_the_attempt_of_each_step():
    buf = io.StringIO()
    show = homotopy_printer(buf)
    show({**entry(1), "attempt": "dilated"})
    show({**entry(1), "attempt": "direct"})
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("  dilated solve, homotopy step  1/9")
    assert lines[1].startswith("  direct solve, homotopy step  1/9")


def test_the_closed_loop_bar_shows_simulated_time_replans_and_fallbacks():
    buf = io.StringIO()
    bar = ClosedLoopBar(buf, mininterval=0.0)
    for k in range(11):
        bar(0.1 * k, 1.0, {"replans": k, "fallbacks": k // 4})
    bar.close()
    text = buf.getvalue()
    assert "1.0/1.0 s simulated" in text and "100%" in text
    assert "10 re-plans, 2 fallbacks" in text
