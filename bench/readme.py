# SPDX-License-Identifier: GPL-3.0-or-later
"""`python -m bench.readme` (`make bench-readme`): copies the latest run's summary into the
top-level README's "Speed against error" section: its machine line and the tables that section
shows (targets, errors, TA_B against embreex, ray order, TA_B / TA_A, the tree for its rays, the
bake), each found by its header row and replaced by the same table of bench/results/latest.md.
The prose around them is not touched: read it again after a run whose standing changed."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECTION, NEXT_SECTION = "## Speed against error", "## Platforms"
MACHINE = "Latest run: "

# The latest.md sections whose tables the README shows; each is found in the README by its
# header row, which must be the same as latest.md's.
TABLES = ["## Targets", "## Errors, all scenes", "## TA_B against embreex", "## Ray order",
          "## TA_B one ray at a time / TA_A", "## A tree for the rays", "## End to end"]


def table_at(lines, start):
    """[start, end) of the table whose first row is lines[start]."""
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return start, end


def table_in_section(lines, heading):
    """The first table after the line starting with `heading`."""
    at = next(i for i, line in enumerate(lines) if line.startswith(heading))
    first = next(i for i in range(at, len(lines)) if lines[i].startswith("|"))
    a, b = table_at(lines, first)
    return lines[a:b]


def machine_line(latest):
    """latest.md's machine line, as the README words it."""
    line = next(line for line in latest if line.startswith("machine: "))
    line = MACHINE + line[len("machine: "):].replace("sightline_kd sightline_kd", "sightline_kd")
    cut = line.find(" Steal time (")
    if cut >= 0:  # the README says the steal share in three words
        share = line[cut:].split(" was ", 1)[1].split(" %", 1)[0]
        line = line[:cut] + f" Steal time {share} %."
    return line


def update(readme_text, latest_text):
    """The README's text with the section's machine line and tables taken from latest.md."""
    lines, latest = readme_text.split("\n"), latest_text.split("\n")
    start = lines.index(SECTION)
    stop = lines.index(NEXT_SECTION, start)
    machine = [i for i in range(start, stop) if lines[i].startswith(MACHINE)]
    if len(machine) != 1:
        raise SystemExit(f"README: expected one '{MACHINE}...' line under '{SECTION}', found {len(machine)}")
    lines[machine[0]] = machine_line(latest)
    for heading in TABLES:
        new = table_in_section(latest, heading)
        hits = [i for i in range(start, stop) if lines[i] == new[0]]
        if len(hits) != 1:
            raise SystemExit(f"README: expected one table with the header of latest.md's '{heading}' under "
                             f"'{SECTION}', found {len(hits)}")
        a, b = table_at(lines, hits[0])
        lines[a:b] = new
        stop += len(new) - (b - a)
    return "\n".join(lines)


def main(argv):
    readme = argv[1] if len(argv) > 1 else os.path.join(ROOT, "README.md")
    latest = argv[2] if len(argv) > 2 else os.path.join(ROOT, "bench", "results", "latest.md")
    with open(readme) as f, open(latest) as g:
        text = update(f.read(), g.read())
    with open(readme, "w") as f:
        f.write(text)
    print(f"{readme}: machine line and {len(TABLES)} tables from {latest}")


if __name__ == "__main__":
    main(sys.argv)
