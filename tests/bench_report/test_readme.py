# SPDX-License-Identifier: GPL-3.0-or-later
"""bench/readme.py: the README's speed section takes the machine line and the tables of
latest.md, and leaves its prose and every other section alone."""
import pytest

from bench import readme


def latest_md(value):
    parts = ["# Sightline benchmark (full run)", "",
             f"machine: a test box, commit {value}. Steal time (the hypervisor running other guests on this VM's cores) "
             "was 3 % of the machine's CPU time during the run.", ""]
    for heading in readme.TABLES:
        parts += [heading + " (this run)", "", "some words", "", f"| {heading[3:]} | value |", "|---|---|",
                  f"| row | {value} |", ""]
    return "\n".join(parts)


def readme_md(value):
    parts = ["# Sightline", "", "| outside | the section |", "|---|---|", "| row | old |", "", readme.SECTION, "",
             "Latest run: an older box.", "", "Prose stays."]
    for heading in readme.TABLES:
        parts += ["", f"| {heading[3:]} | value |", "|---|---|", f"| row | {value} |", "| another row | gone |"]
    return "\n".join(parts + ["", readme.NEXT_SECTION, "", "| outside | the section |", "|---|---|", "| row | old |"])


def test_the_section_takes_latest_tables_and_machine_line():
    out = readme.update(readme_md("old"), latest_md("new")).split("\n")
    assert "Latest run: a test box, commit new. Steal time 3 %." in out
    assert "Prose stays." in out
    assert out.count("| row | new |") == len(readme.TABLES)
    assert "| another row | gone |" not in out
    assert out.count("| row | old |") == 2  # the tables outside the section


def test_a_table_missing_from_the_readme_is_an_error():
    text = readme_md("old").replace("| Targets | value |", "| Targets | other column |")
    with pytest.raises(SystemExit, match="Targets"):
        readme.update(text, latest_md("new"))


def test_the_host_reference_reaches_latest_md_and_the_readme():
    from bench import machine, report
    note = machine.reference_note(0.1234, 0.1301)
    assert "123 ms at the start, 130 ms at the end" in note
    assert f"median of {machine.HOST_REFERENCE_ROUNDS})" in note
    assert "median of 3)" in machine.reference_note(0.1, 0.1, rounds=3)
    assert machine.reference_note(None, 0.1) == ""
    info = {"cpu": "a test box", "cores": 2, "load_start": (0.1, 0.2, 0.3), "load_end": (0.1, 0.2, 0.3),
            "kernel": "7", "date": "today", "versions": {}, "commit": "new", "seconds": 1.0, "mode": "full",
            "reference_start": 0.1234, "reference_end": 0.1301, "steal": 0.03}
    text = report.markdown([], [], info, None)
    machine_line = next(line for line in text.split("\n") if line.startswith("machine: "))
    assert note in machine_line and machine_line.endswith("during the run.")
    line = readme.machine_line([machine_line])
    assert note in line and line.endswith(" Steal time 3 %.")


def test_host_reference_seconds_times_a_sort():
    from bench import machine
    seconds = machine.host_reference_seconds(rounds=1)
    assert 0 < seconds < 10
