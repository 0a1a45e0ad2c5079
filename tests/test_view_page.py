"""The line status page in a real browser (issue 28): Debian's chromium, headless, driven by
Playwright, reading the live channels of a line at work (the engine of ``feeder-model view``,
in this process) over the Foxglove WebSocket protocol. One browser for the module, two lines:
config/line_example.yaml served without --allow-commands, and tests/view_faults.yaml (a station
that starves, then its sensor time-out latches; a steady feeder) with --allow-commands; each
line's page is reused by the tests that read it.

The expected values come from outside the page: the feeders are the line file's sections, the
colours the diagnostic levels' colours of the page's style sheet (docs/view_page.md), the
values those the line itself holds (its FeederRun objects) or published (an independent
protocol client's record).
"""

import os
import shutil

import pytest

from view_page_support import FAULTS, ROOT, LiveLine, browser_or_skip, line_feeders
from wait_support import wait_until

pytestmark = pytest.mark.browser

ERROR_RGB = "rgb(198, 40, 40)"        # --error: #c62828, diagnostic level 2
ARTIFACTS = ROOT / "build" / "artifacts"
DEADLINE_MS = 60_000                  # generous waits on a loaded machine (events, not sleeps)
# the waits poll on a timer: requestAnimationFrame (Playwright's default) never fires in a
# page that is not in front, as 19 of the 20 pages of the crowd test are
POLL_MS = 100
STARVING, STEADY = "/faults/starving", "/faults/steady"


@pytest.fixture(scope="module")
def browser():
    browser = browser_or_skip()
    yield browser
    browser.close()


@pytest.fixture(scope="module")
def example(browser):
    """config/line_example.yaml at work, served without --allow-commands, and a page on it."""
    line = LiveLine(ROOT / "config" / "line_example.yaml", allow_commands=False)
    page = browser.page(line.page_url)
    yield line, page
    page.close()
    line.stop()


@pytest.fixture(scope="module")
def faults(browser):
    """tests/view_faults.yaml at work (3x real time), served with --allow-commands."""
    line = LiveLine(FAULTS, allow_commands=True, speed=3.0)
    page = browser.page(line.page_url)
    yield line, page
    page.close()
    line.stop()


def tile(page, ns):
    return page.locator(f'.tile[data-feeder="{ns}"]')


def wait_for_data(page, count):
    """Until ``count`` tiles have shown a status from the server (not only their advert)."""
    page.wait_for_function(
        "n => window.feederView && "
        "[...window.feederView.feeders.values()].filter(f => f.last).length >= n",
        arg=count, timeout=DEADLINE_MS, polling=POLL_MS)


def wait_for_status(page, ns, condition, arg=None):
    """Until the page's last status of ``ns`` satisfies the JS ``condition(s, arg)``."""
    page.wait_for_function(
        f"([ns, arg]) => {{ const f = window.feederView.feeders.get(ns);"
        f" if (!f || !f.last) return false; const s = f.last; return {condition}; }}",
        arg=[ns, arg], timeout=DEADLINE_MS, polling=POLL_MS)


def header_colour(page, ns):
    return tile(page, ns).locator("header").evaluate("el => getComputedStyle(el).backgroundColor")


def test_one_tile_per_feeder_of_the_example_line(example):
    """Catches a page that misses a feeder (a topic filter too narrow), doubles one (a tile per
    channel instead of per namespace), or shows the line total as a feeder."""
    line, page = example
    feeders = line_feeders()
    assert len(feeders) == 4
    wait_for_data(page, len(feeders))
    shown = page.locator(".tile").evaluate_all("tiles => tiles.map(t => t.dataset.feeder)")
    assert shown == feeders
    assert page.locator("#line-feeders").inner_text() == str(len(feeders))
    station = tile(page, "/line1/feeder_a").locator(".queue-text").inner_text()
    capacity = line.feeder("/line1/feeder_a").station.station.capacity
    assert station.endswith(f"/ {capacity} parts")
    assert tile(page, "/line1/feeder_b").locator(".queue-text").inner_text() == "no station"


def test_a_sensor_time_out_turns_its_tile_to_the_error_colour_within_2_s(faults):
    """Catches a level that does not reach the tile's colour (a class name out of step with the
    style sheet), the time-out alarm not shown, or a page that redraws too seldom: issue 28
    asks ≤ 2 s from the line's computing the ERROR to the tile's turning red."""
    line, page = faults
    wait_for_status(page, STARVING, "s.level === 2 && s.alarms.sensor_timeout")
    # the page redraws at most 10 times a second: the colour follows the status within 0.1 s
    # (read at once, a loaded run once saw the amber of the status before)
    page.wait_for_function(
        "([ns, rgb]) => getComputedStyle(document.querySelector("
        "`.tile[data-feeder=\"${ns}\"] header`)).backgroundColor === rgb",
        arg=[STARVING, ERROR_RGB], timeout=DEADLINE_MS, polling=POLL_MS)
    assert header_colour(page, STARVING) == ERROR_RGB
    change = page.evaluate("ns => window.feederView.feeders.get(ns).levelChange", STARVING)
    assert change["level"] == 2
    latency_s = change["pageMs"] / 1000.0 - change["wallS"]
    assert 0.0 <= latency_s <= 2.0, f"the tile turned red {latency_s:.2f} s after the line's ERROR"
    assert line.feeder(STARVING).operator.error       # the line's own latch
    alarm = tile(page, STARVING).locator('.alarm[data-alarm="sensor_timeout"]')
    assert alarm.get_attribute("data-active") == "true"
    assert page.locator("#line-total").get_attribute("data-level") == "2"
    assert header_colour(page, STEADY) != ERROR_RGB


def test_a_starved_station_shows_on_its_tile(faults):
    """Catches a starvation alarm or an empty queue that the tile does not show (the queue bar
    left at its last fill, the alarm chip never lit)."""
    line, page = faults
    wait_for_status(page, STARVING, "s.alarms.starved && s.queue_parts === 0")
    assert line.feeder(STARVING).station.station.machine_starved
    alarm = tile(page, STARVING).locator('.alarm[data-alarm="starved"]')
    assert alarm.get_attribute("data-active") == "true"
    capacity = line.feeder(STARVING).station.station.capacity
    assert tile(page, STARVING).locator(".queue-text").inner_text() == f"0 / {capacity} parts"
    assert tile(page, STARVING).locator(".queue-bar .fill").evaluate("el => el.style.width") == "0%"


def test_the_trend_of_a_clicked_feeder_has_points_from_the_last_seconds(example):
    """Catches a trend that plots nothing, plots another feeder than the one clicked, or keeps
    old points only (a buffer that stops growing)."""
    line, page = example
    ns = line_feeders()[2]
    tile(page, ns).locator(".name").click()
    assert page.locator("#trend-feeder").inner_text() == ns
    # two seconds of a 10 Hz stream at least; the newest point less than a second old
    page.wait_for_function("() => window.feederView.plot && window.feederView.plot.data[0].length >= 20",
                           timeout=DEADLINE_MS)
    xs, amplitudes, last = page.evaluate(
        """ns => { const p = window.feederView.plot;
                   return [p.data[0], p.data[1], window.feederView.feeders.get(ns).last]; }""", ns)
    assert all(b > a for a, b in zip(xs, xs[1:])), "the trend's times must increase"
    assert last["stamp_s"] - xs[-1] < 1.0
    period = line.view.runner.update_period_s
    assert 19 * period - 1e-6 <= xs[-1] - xs[-20] <= 5.0    # the last twenty: recent seconds
    published = line.published(ns, xs[-1])
    assert published["feeder"] == ns
    assert amplitudes[-1] == pytest.approx(published["bowl_acceleration_m_s2"])


def test_soft_stop_and_restart_with_allow_commands(faults):
    """Catches a command that never leaves the page (no client advertise, a wrong opcode or
    channel id), one sent to another feeder, or a restart that does not bring the target back."""
    line, page = faults
    wanted = line.set_target(STEADY)
    wait_for_status(page, STEADY, "Math.abs(s.target_acceleration_m_s2 - arg) < 1e-9", wanted)
    tile(page, STEADY).locator('button[data-command="soft_stop"]').click()
    wait_for_status(page, STEADY, "s.target_acceleration_m_s2 === 0")
    assert line.target(STEADY) == 0.0
    assert line.accepted(STEADY)["soft_stop"] == 1
    assert line.accepted(STARVING)["soft_stop"] == 0
    tile(page, STEADY).locator('button[data-command="restart"]').click()
    wait_for_status(page, STEADY, "Math.abs(s.target_acceleration_m_s2 - arg) < 1e-9", wanted)
    assert line.target(STEADY) == wanted
    assert line.accepted(STEADY) == {"soft_stop": 1, "restart": 1, "reset_timeout": 0}
    result = tile(page, STEADY).locator(".command-result")
    assert result.get_attribute("data-accepted") == "true"


def test_without_allow_commands_the_click_is_refused(example):
    """Catches a page that sends commands the server was not told to accept (the page's own
    switch ignored), or buttons that look usable while they are not."""
    line, page = example
    ns = line_feeders()[0]
    wait_for_data(page, len(line_feeders()))
    before = line.target(ns)
    button = tile(page, ns).locator('button[data-command="soft_stop"]')
    assert button.get_attribute("aria-disabled") == "true"
    button.click(force=True)    # a real mouse click; force: Playwright waits for aria-enabled
    result = tile(page, ns).locator(".command-result")
    assert result.get_attribute("data-accepted") == "false"
    assert "--allow-commands" in result.inner_text()
    # a second more of status messages (4 feeders at 10 Hz), and still nothing arrived
    received = page.evaluate("() => window.feederView.received")
    page.wait_for_function("n => window.feederView.received >= n", arg=received + 40,
                           timeout=DEADLINE_MS)
    assert page.evaluate("() => window.feederView.commandsSent") == 0
    assert line.client_messages() == 0
    assert line.accepted(ns) == {"soft_stop": 0, "restart": 0, "reset_timeout": 0}
    assert line.target(ns) == before


@pytest.mark.slow
def test_twenty_pages_and_a_page_that_disconnects_harm_nothing(browser, faults):
    """Catches a server that stalls on a slow or vanished client (a blocking send, a full queue
    that stops the line), a page server that refuses the 20th tablet, or a line that loses a
    drive command or an operator command meanwhile (its own counters)."""
    line, page = faults
    before = line.counters()
    pages = [browser.page(line.page_url, wait_until="commit") for _ in range(20)]
    try:
        for other in pages:
            wait_for_data(other, len(line.feeders))
        pages.pop(7).close()                     # one tablet gone mid-stream
        received = [p.evaluate("() => window.feederView.received") for p in (page, pages[-1])]
        for other, count in zip((page, pages[-1]), received):   # the others read on
            other.wait_for_function("n => window.feederView.received >= n", arg=count + 20,
                                    timeout=DEADLINE_MS, polling=POLL_MS)
    finally:
        for other in pages:
            other.close()
    wait_for_status(page, STARVING, "s.alarms.sensor_timeout")
    resets = line.accepted(STARVING)["reset_timeout"]
    tile(page, STARVING).locator('button[data-command="reset_timeout"]').click()
    wait_for_status(page, STARVING, "!s.alarms.sensor_timeout")
    assert line.accepted(STARVING)["reset_timeout"] == resets + 1
    assert line.running()
    # the line runs on while the counters are read: a command sent but not yet applied in
    # the line's thread is in flight, not lost (seen once as 840 of 841); a lost one leaves
    # every later read short, so a read with none missing within the deadline shows none lost
    reads = []

    def none_in_flight():
        reads.append(line.counters())
        return all(applied == sent for _, sent, applied in reads[-1].values())
    wait_until(none_in_flight, 10.0, 0.005)
    after = reads[-1]
    for ns, (ticks, sent, applied) in after.items():
        assert ticks > before[ns][0], f"{ns}: the line stopped stepping"
        assert applied == sent, f"{ns}: {sent - applied} drive commands lost"


def test_screenshot(example):
    """The page as a tablet shows it (a test artefact, build/artifacts/view_page.png; the docs'
    docs/img/view_page.png with FEEDER_MODEL_DOCS_SCREENSHOTS=1, scripts/make_docs_figures.sh).
    Catches a page that renders blank (a script error before the first tile)."""
    line, page = example
    page.set_viewport_size({"width": 1280, "height": 860})
    ns = "/line1/feeder_a"
    tile(page, ns).locator(".name").click()
    page.wait_for_function("() => window.feederView.plot.data[0].length >= 50",
                           timeout=DEADLINE_MS)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "view_page.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    if os.environ.get("FEEDER_MODEL_DOCS_SCREENSHOTS") == "1":
        shutil.copyfile(shot, ROOT / "docs" / "img" / "view_page.png")
