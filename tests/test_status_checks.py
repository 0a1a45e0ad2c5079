"""The service's status as small checks merged by level (issue 26, item 4), as
diagnostic_updater merges its tasks: the merge rule by hand, and the checks' order."""

import doctest

import feeder_model.core.status
from feeder_model.core.status import Finding, Level, merge_findings
from feeder_model.service import STATUS_CHECKS


def test_the_first_message_stands_until_something_is_worse():
    """Catches an OK check that overwrites the first OK line (the 'bowl ... m/s^2' line lost to
    an empty message), and a WARN that does not replace an OK line."""
    status = merge_findings([Finding(values=(("a", "1"),)), Finding(Level.OK, "bowl 9.6"),
                             Finding(Level.OK, "other"), None, Finding(values=(("b", "2"),))])
    assert (status.level, status.message, status.values) == (Level.OK, "bowl 9.6",
                                                            (("a", "1"), ("b", "2")))
    status = merge_findings([Finding(Level.OK, "bowl 9.6"), Finding(Level.WARN, "near mode 3")])
    assert (status.level, status.message) == (Level.WARN, "near mode 3")


def test_further_reasons_are_appended_and_a_worse_one_replaces():
    """Catches a second WARN that replaces the first (an operator sees only one reason), a
    WARN after an ERROR that lowers the level, and an ERROR appended instead of replacing."""
    status = merge_findings([Finding(Level.OK, "ok"), Finding(Level.WARN, "near"),
                             Finding(Level.WARN, "stale")])
    assert (status.level, status.message) == (Level.WARN, "near; stale")
    status = merge_findings([Finding(Level.WARN, "near"), Finding(Level.ERROR, "strike"),
                             Finding(Level.WARN, "stale")])
    assert (status.level, status.message) == (Level.ERROR, "strike; stale")


def test_an_overriding_finding_replaces_everything_before_it():
    """Catches a rejected command (or an inactive node) whose line is appended to the others,
    or that keeps a higher level from before (an inactive node reporting a strike's ERROR)."""
    status = merge_findings([Finding(Level.ERROR, "strike"),
                             Finding(Level.ERROR, "rejected x", overrides=True)])
    assert (status.level, status.message) == (Level.ERROR, "rejected x")
    status = merge_findings([Finding(Level.ERROR, "strike"),
                             Finding(Level.WARN, "inactive", overrides=True)])
    assert (status.level, status.message) == (Level.WARN, "inactive")


def test_the_checks_run_in_the_order_of_their_values():
    """Catches a reordering that moves the rejection (the overriding ERROR) before the
    others, or the identity values (architecture, counters) from the head of the list."""
    names = [check.__name__ for check in STATUS_CHECKS]
    assert names == ["identity", "drive", "operating_point", "supply", "conveying",
                     "staleness", "rejection"]


def test_the_status_module_examples_run():
    """Catches the documented merge example drifting from the code."""
    assert doctest.testmod(feeder_model.core.status).failed == 0
