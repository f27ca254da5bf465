"""The hostile-input suite: counts of generated cases, printed at the end of the run."""

from __future__ import annotations

from _hostile import CASES


def pytest_terminal_summary(terminalreporter):
    if not CASES:
        return
    total = sum(sum(c.values()) for c in CASES.values())
    terminalreporter.write_sep("-", f"hostile input: {total} generated cases")
    for suite, counts in sorted(CASES.items()):
        outcome = ", ".join(f"{name} {n}" for name, n in counts.most_common())
        terminalreporter.write_line(f"{suite:<12} {sum(counts.values()):>6}  {outcome}")
