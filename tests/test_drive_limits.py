"""Drive command validation (feeder_model.core.drive): the exact one-line messages, the limits
inclusive, the first bad entry of an array named. Every expected message is written out here."""

import math

import pytest

from feeder_model.core.drive import check_frequencies, check_frequency, check_magnet_force
from feeder_model.core.errors import DriveCommandError


@pytest.mark.parametrize("call, value, message", [
    (check_frequency, True, "frequency_hz=True: must be a number (Hz)"),
    (check_frequency, "49", "frequency_hz='49': must be a number (Hz)"),
    (check_frequency, 0.0, "frequency_hz=0.0: must be positive"),
    (check_frequency, math.inf, "frequency_hz=inf: must be finite"),
    (check_frequency, 2e4, "frequency_hz=20000.0: outside [0.001, 10000] Hz"),
    (check_magnet_force, None, "magnet_force_n=None: must be a number (N)"),
    (check_magnet_force, -1.0, "magnet_force_n=-1.0: must be positive or 0 (drive off)"),
    (check_magnet_force, 2e6, "magnet_force_n=2000000.0: outside [0, 1e+06] N"),
])
def test_a_bad_drive_command_is_one_line_naming_value_and_reason(call, value, message):
    # Bugs caught: a bool taken for a number (``and`` for ``or`` in the type check), the
    # "or 0 (drive off)" hint on a frequency (0 Hz is not "off") or missing on a force, a unit
    # lost or wrong in the message.
    with pytest.raises(DriveCommandError) as error:
        call(value)
    assert str(error.value) == message


def test_the_limits_are_inclusive_and_zero_force_is_the_drive_off():
    # Bugs caught: > for >= at 1 mHz, < for <= at 10 kHz, 0 N refused.
    assert check_frequency(1e-3) == 1e-3 and check_frequency(1e4) == 1e4
    assert check_magnet_force(0) == 0.0 and check_magnet_force(1e6) == 1e6
    assert check_frequencies([1e-3, 45.0, 1e4]).tolist() == [1e-3, 45.0, 1e4]


@pytest.mark.parametrize("frequencies, message", [
    ([45.0, 2e4, math.nan], "frequencies_hz[1]: frequency_hz=20000.0: outside [0.001, 10000] Hz"),
    ([2e4, 45.0], "frequencies_hz[0]: frequency_hz=20000.0: outside [0.001, 10000] Hz"),
    ([45.0, math.nan], "frequencies_hz[1]: frequency_hz=nan: must be finite"),
    ([45.0, -1.0], "frequencies_hz[1]: frequency_hz=-1.0: must be positive"),
    ([[45.0, 46.0]], "frequencies_hz: must be a non-empty 1-D array, got shape (1, 2)"),
    ([], "frequencies_hz: must be a non-empty 1-D array, got shape (0,)"),
    (["a", "b"], "frequencies_hz=['a', 'b']: must be numbers (Hz)"),
])
def test_a_bad_frequency_array_names_its_first_bad_entry(frequencies, message):
    # Bugs caught: above-range entries passed (``|`` for ``&`` in the range mask), the second
    # bad entry named instead of the first, a 2-D array accepted (``and`` for ``or``), strings
    # reaching numpy (a TypeError instead of the message).
    with pytest.raises(DriveCommandError) as error:
        check_frequencies(frequencies)
    assert str(error.value) == message
