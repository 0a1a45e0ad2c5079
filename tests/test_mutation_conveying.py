"""conveying/maps against its documented rules: the map is the single-drive model
(FeederModel.convey) on every point of a linspace grid, NaN where the parts run away; the grid's
bad input is one line naming the option; the CSV is one row per drive with the header's units
and empty cells for a runaway. Written for scripts/mutation.sh (issue 25, fifth session, m5a);
each test names the bug it catches. (plot_map draws the figure: a named exclusion.)"""

import csv
import math

import numpy as np
import pytest

import feeder_model
from feeder_model.conveying.maps import ConveyingMap, conveying_map, write_csv
from feeder_model.core.errors import ConveyingError


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def test_the_map_is_the_single_drive_model_at_every_grid_point(bfv):
    """A 2 x 2 grid (49-50 Hz, 200-300 N): the frequencies and forces are the linspace's
    ends, and every cell is FeederModel.convey at that drive (velocity, feed rate, throw
    number, fractions, regime, period, the periods integers). Bugs: a cell of another drive
    (the indices swapped, the force of the first row everywhere), a quantity of another key,
    the grid's ends off, the periods stored as floats (1.0 cycles in the JSON)."""
    result = conveying_map(bfv, (49.0, 50.0, 2), (200.0, 300.0, 2))
    assert list(result.frequency_hz) == [49.0, 50.0]
    assert list(result.magnet_force_n) == [200.0, 300.0]
    for i, force in enumerate((200.0, 300.0)):
        for j, frequency in enumerate((49.0, 50.0)):
            direct = bfv.convey(frequency, force)
            assert result.mean_velocity[i, j] == direct.mean_velocity
            assert result.feed_rate[i, j] == direct.feed_rate
            assert result.throw_number[i, j] == direct.throw_number
            assert result.flight_fraction[i, j] == direct.flight_fraction
            assert result.slide_fraction[i, j] == direct.slide_fraction
            assert result.regime[i, j] == direct.regime
            assert result.period_cycles[i, j] == direct.period_cycles
    assert result.mean_velocity[0, 0] != result.mean_velocity[1, 0]
    assert result.period_cycles.dtype.kind == "i"      # documented: ndarray of int


def test_the_map_without_forces_is_at_the_parameter_magnet_force_and_nan_for_a_runaway():
    """On a 30 deg track (the BFV's friction angle 21.8 deg) at 50 Hz the parts run away: the
    map's velocity and feed rate are NaN there, the regime 'runaway'; without forces the map
    is at the parameter magnet_force (325 N). Bugs: a runaway's growing velocity kept as a
    number, the default force not the parameter's."""
    steep = feeder_model.load("bfv", {"track_angle_deg": 30.0})
    result = conveying_map(steep, (50.0, 50.0, 1))
    assert list(result.magnet_force_n) == [325.0]
    assert result.regime[0, 0] == "runaway"
    assert math.isnan(result.mean_velocity[0, 0]) and math.isnan(result.feed_rate[0, 0])
    direct = steep.convey(50.0)
    assert result.throw_number[0, 0] == direct.throw_number


@pytest.mark.parametrize("frequencies, forces, message", [
    ((45.0, 50.0, 0), None, "--sweep points=0: must be an integer in [1, 100000]"),
    ((45.0, 50.0, 100_001), None, "--sweep points=100001: must be an integer in [1, 100000]"),
    ((45.0, 50.0, True), None, "--sweep points=True: must be an integer in [1, 100000]"),
    ((45.0, 50.0, 2.0), None, "--sweep points=2.0: must be an integer in [1, 100000]"),
    ((0.0, 50.0, 2), None, "--sweep start=0.0: must be finite and > 0"),
    ((45.0, math.inf, 2), None, "--sweep stop=inf: must be finite and > 0"),
    ((45.0, 40.0, 2), None, "--sweep stop=40.0: must be >= start (45.0)"),
    ((45.0, 50.0, 2), (300.0, -1.0, 2), "--amplitude-sweep stop=-1.0: must be finite and > 0"),
])
def test_a_bad_grid_is_one_line_naming_the_option(bfv, frequencies, forces, message):
    """Bugs: a grid of no point or of more than MAX_POINTS let through, True taken as 1 point,
    a zero or infinite end, a reversed grid, the force grid's errors named as the sweep's."""
    with pytest.raises(ConveyingError) as info:
        conveying_map(bfv, frequencies, forces)
    assert str(info.value) == message


def test_a_one_point_and_a_full_grid_are_accepted():
    """The grid's closed ends: 1 point and MAX_POINTS (100000) points, start = stop. Bugs: the
    range's ends refused (`<` for `<=`)."""
    from feeder_model.conveying.maps import _grid
    assert list(_grid("--sweep", 50.0, 50.0, 1)) == [50.0]
    assert _grid("--sweep", 40.0, 60.0, 100_000).size == 100_000
    assert list(_grid("--sweep", 40.0, 60.0, np.int64(3))) == [40.0, 50.0, 60.0]


def test_the_csv_is_one_row_per_drive_with_units_and_empty_runaway_cells(tmp_path):
    """A hand-made 2 x 2 map (forces 200, 300 N by 49, 50 Hz, one runaway): the header with
    its units, then the rows force by force, frequency by frequency, 9 significant digits,
    empty velocity and feed rate where NaN. Bugs: rows out of order, 'nan' in a cell, a column
    of another quantity, the period as a float."""
    nan = math.nan
    result = ConveyingMap(
        frequency_hz=np.array([49.0, 50.0]), magnet_force_n=np.array([200.0, 300.0]),
        mean_velocity=np.array([[0.0125, 0.015], [nan, 0.02]]),
        feed_rate=np.array([[30.0, 36.0], [nan, 48.0]]),
        throw_number=np.array([[0.5, 0.75], [1.25, 1.5]]),
        flight_fraction=np.array([[0.0, 0.0], [0.25, 0.375]]),
        slide_fraction=np.array([[0.5, 0.625], [0.0, 0.125]]),
        regime=np.array([["sliding", "sliding"], ["runaway", "hopping"]], dtype=object),
        period_cycles=np.array([[1, 1], [1, 2]]))
    path = write_csv(result, tmp_path / "map.csv")
    assert path == tmp_path / "map.csv"
    rows = list(csv.reader(path.open(newline="")))
    assert rows == [
        ["frequency [Hz]", "magnet_force [N]", "mean_velocity [m/s]", "feed_rate [parts/min]",
         "regime", "throw_number [-]", "flight_fraction [-]", "slide_fraction [-]",
         "period_cycles [-]"],
        ["49", "200", "0.0125", "30", "sliding", "0.5", "0", "0.5", "1"],
        ["50", "200", "0.015", "36", "sliding", "0.75", "0", "0.625", "1"],
        ["49", "300", "", "", "runaway", "1.25", "0.25", "0", "1"],
        ["50", "300", "0.02", "48", "hopping", "1.5", "0.375", "0.125", "2"],
    ]
    with pytest.raises(ConveyingError, match=r"map\.csv: cannot write the CSV: "):
        write_csv(result, tmp_path / "missing" / "map.csv")
