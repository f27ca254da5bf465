"""Write docs/experiments.md, the reference of the experiment files, from the schema.

Usage: ``python docs/make_experiments.py`` (a test checks that the page is current).
"""

from __future__ import annotations

from pathlib import Path

from wmm_pin.experiments.docs import schema_markdown

PAGE = Path(__file__).with_name("experiments.md")


def main() -> None:
    PAGE.write_text(schema_markdown(), encoding="utf-8")
    print(f"wrote {PAGE}")


if __name__ == "__main__":
    main()
