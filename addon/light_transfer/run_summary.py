"""Unlit and warned targets as a person reads them: grouped by reason.

A target collection of a city holds hundreds of objects that share one reason (empties used as
parents, cameras, collection instances): one line per object drowns the one target that needs
attention.  The panel's Last Run and the headless summary both show one entry per reason, the
reasons in the order their first object came, each with its objects' names.
"""

from collections.abc import Mapping


def by_reason(reasons: Mapping[str, str]) -> list[tuple[str, list[str]]]:
    """{object name: reason} as [(reason, [names])], reasons in the order of their first name in
    `reasons` (the scene's order), names in that order too."""
    grouped: dict[str, list[str]] = {}
    for name, why in reasons.items():
        grouped.setdefault(str(why), []).append(str(name))
    return list(grouped.items())


def names_line(names: list[str], shown: int = 3) -> str:
    """The first `shown` names, then how many more ("Empty, Empty.001, Camera and 12 more")."""
    if not names:
        return ""
    head = ", ".join(names[:shown])
    rest = len(names) - shown
    return f"{head} and {rest} more" if rest > 0 else head


def summary_lines(reasons: Mapping[str, str]) -> list[str]:
    """One line per reason for a log: "NAME: reason" for a reason of one object,
    "N objects (names...): reason" for more."""
    lines = []
    for why, names in by_reason(reasons):
        if len(names) == 1:
            lines.append(f"{names[0]}: {why}")
        else:
            lines.append(f"{len(names)} objects ({names_line(names)}): {why}")
    return lines
