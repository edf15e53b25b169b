"""Unlit and warned targets grouped by reason (light_transfer.run_summary): what Last Run and
the headless summary show for a city's target collection."""

from light_transfer import run_summary


def test_objects_sharing_a_reason_become_one_entry_in_first_seen_order():
    reasons = {"Empty": "not a mesh (empty)", "Tower": "its evaluated mesh has no faces",
               "Empty.001": "not a mesh (empty)", "Camera": "not a mesh (camera)",
               "Empty.002": "not a mesh (empty)"}
    assert run_summary.by_reason(reasons) == [
        ("not a mesh (empty)", ["Empty", "Empty.001", "Empty.002"]),
        ("its evaluated mesh has no faces", ["Tower"]),
        ("not a mesh (camera)", ["Camera"]),
    ]


def test_a_log_line_per_reason_names_three_objects_and_counts_the_rest():
    reasons = {f"Empty.{i:03d}": "not a mesh (empty)" for i in range(40)}
    reasons["Tower"] = "its transform is singular (zero scale)"
    lines = run_summary.summary_lines(reasons)
    assert lines == [
        "40 objects (Empty.000, Empty.001, Empty.002 and 37 more): not a mesh (empty)",
        "Tower: its transform is singular (zero scale)",
    ]
    assert run_summary.summary_lines({}) == []
    assert run_summary.names_line(["A", "B"]) == "A, B"
