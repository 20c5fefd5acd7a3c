#!/usr/bin/env python3
"""Build docs/mechanics-guide.md from mechanics-guide.tmpl.md and the captures in docs/captures/."""
import pathlib
import re

here = pathlib.Path(__file__).parent
tmpl = (here / "mechanics-guide.tmpl.md").read_text()


def capture(m):
    return (here / "captures" / f"{m.group(1)}.txt").read_text().rstrip("\n")


(here / "mechanics-guide.md").write_text(re.sub(r"@@([a-z0-9-]+)@@", capture, tmpl))
