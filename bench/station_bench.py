"""Station speed: one hour of station time with the track-control loop.

    .venv/bin/python bench/station_bench.py [--quick]

Station: ``config/station_example.yaml`` (the BFV feeding a machine, single-sensor track
control, hopper, random machine stops), seed 1. Timed, in the same run:

* **event-driven** (:func:`feeder_model.station.simulation.simulate_station`'s loop): the
  station and its track control advanced event by event in one call;
* **controller loop** (the target: <= 30 s for an hour): the station advanced in ticks of
  ``1 / LOOP_HZ`` with the track control *outside* it, fed the sensors' states every tick
  and commanding the feeder, as ``feeder_controller_node`` will run it against
  ``feeder_sim_node``'s sensor topics;
* the conveying table (built once per station, before either run).

Printed: the seconds, the loop's ratio to the event-driven run, and the KPIs of both (they
agree to the loop's tick: its switches are late by up to one tick).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))

from feeder_model.model import FeederModel  # noqa: E402
from feeder_model.station.feed import FeedTable  # noqa: E402
from feeder_model.station.settings import read_station_config  # noqa: E402
from feeder_model.station.simulation import Station  # noqa: E402
from feeder_model.station.track_control import TrackControl  # noqa: E402

LOOP_HZ = 100.0
TARGET_S = 30.0
SEED = 1


def controller_loop(config, model, table, duration_s: float, rate_hz: float = LOOP_HZ):
    """The station ticked at ``rate_hz`` with the track control fed from outside."""
    station = Station(config, SEED, model, table, control=None)
    control = TrackControl(config.control.track)
    slots = config.control.sensor_slots()
    seen = dict(control.covered)
    ticks = int(round(duration_s * rate_hz))
    for k in range(1, ticks + 1):
        now = k / rate_hz
        station.advance_to(now)
        for name, slot in slots.items():   # each tick: the sensor topic's value
            covered = station.sensor_covered(slot)
            if covered != seen[name]:      # the controller acts on its edges
                seen[name] = covered
                control.sensor(name, covered, now)
        control.advance(now)
        station.command_feeder(control.feeder_on)
    return station.result(), len(control.switches)


def bench_station(duration_s: float = 3600.0) -> dict:
    config = read_station_config("station_example")
    model = FeederModel(config.feeder)
    st = config.station
    t = time.perf_counter()
    table = FeedTable(model, config.drive, st.part_mass,
                      (st.initial_parts, st.refill_below_parts))
    table_s = time.perf_counter() - t
    t = time.perf_counter()
    station = Station(config, SEED, model, table)
    station.advance_to(duration_s)
    event = station.result()
    event_s = time.perf_counter() - t
    t = time.perf_counter()
    loop, loop_switches = controller_loop(config, model, table, duration_s)
    loop_s = time.perf_counter() - t
    keys = ("parts_delivered", "machine_starved_fraction", "feeder_duty_cycle",
            "feeder_switches", "mean_queue_parts")
    return {"duration_s": duration_s, "table_s": table_s, "event_driven_s": event_s,
            "controller_loop_s": loop_s, "loop_hz": LOOP_HZ,
            "loop_vs_event_driven": loop_s / event_s,
            "met": loop_s + table_s <= TARGET_S * duration_s / 3600.0,
            "event_driven": {k: event.to_dict()[k] for k in keys},
            "controller_loop": {**{k: loop.to_dict()[k] for k in keys},
                                "feeder_switches": loop_switches}}


def summary_line(r: dict) -> str:
    return (f"station {r['duration_s']:.0f} s: controller loop at {r['loop_hz']:.0f} Hz "
            f"{r['controller_loop_s']:.1f} s = {r['loop_vs_event_driven']:.1f}x the "
            f"event-driven run ({r['event_driven_s']:.2f} s); conveying table "
            f"{r['table_s']:.2f} s  [target <= {TARGET_S:.0f} s per hour: "
            f"{'met' if r['met'] else 'NOT met'}]")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 minutes instead of an hour")
    args = parser.parse_args(argv)
    result = bench_station(360.0 if args.quick else 3600.0)
    print(summary_line(result))
    print("  event-driven   :", result["event_driven"])
    print("  controller loop:", result["controller_loop"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
