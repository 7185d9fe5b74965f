"""Put ``make run``'s results table into the README, between its markers (``make run`` calls
this after ``sourceseek reproduce``; the command itself writes only under ``--out``).
"""

import sys
from pathlib import Path

START, END = "<!-- results: made by make run -->", "<!-- /results -->"


def main(summary: str, readme: str) -> None:
    table = Path(summary).read_text().strip()
    path = Path(readme)
    text = path.read_text()
    if START not in text or END not in text:
        sys.exit(f"{readme} has no {START} ... {END} block")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{START}\n{table}\n{END}{tail}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
