"""Shared code of the input-signal examples stop_and_go.py and speed_ramp.py (SPEC.md §10).

Builds fmpy input tables (a structured array with a 'time' field and one field per FMU input), runs
``fmpy.simulate_fmu`` with a fixed communication step h and writes columns as CSV. fmpy interpolates
the table linearly and holds it beyond its ends; a repeated time stamp makes a step. Co-simulation
semantics: the inputs at t are held over the step [t, t + h], so the output row at t + h is the state
after that step.
"""

import argparse
import csv
import os

import fmpy
import numpy as np

from turntrac import BASE_CASE

FMU = os.path.join("build", "TerrainTrack.fmu")


def parser(doc):
    """Argument parser of an example: FMU path (positional, optional) and --out."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("fmu", nargs="?", default=FMU, help=f"the FMU (default: {FMU})")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    return p


def steps(segments, stop_time):
    """Piecewise-constant crawler speeds: segments [(t_start, v_left, v_right), ...] until stop_time.

    Returns (time, v_left, v_right) with every switching time listed twice (a step in fmpy).
    """
    ends = [s[0] for s in segments[1:]] + [stop_time]
    rows = [row for (t0, vl, vr), t1 in zip(segments, ends) for row in ((t0, vl, vr), (t1, vl, vr))]
    return tuple(np.array(col, dtype=float) for col in zip(*rows))


def signals(time, v_left, v_right, **vehicle):
    """fmpy input table of the crawler speeds; W, B, L, b constant (base case unless given).

    The coupling inputs (SPEC §11) are those of a vehicle that follows its belts exactly: belt speeds
    equal to the crawler speeds, no lateral velocity, the yaw rate of the speeds, (v_right - v_left)/B.
    fmpy then has a value for every input (it warns of each input missing from the table)."""
    vehicle = {k: vehicle.get(k, BASE_CASE[k]) for k in ("W", "B", "L", "b")}
    names = ["time", "v_left", "v_right", *vehicle, "belt_left", "belt_right", "w", "yaw_rate"]
    table = np.zeros(len(time), dtype=[(n, np.float64) for n in names])
    table["time"], table["v_left"], table["v_right"] = time, v_left, v_right
    for name, value in vehicle.items():
        table[name] = value
    table["belt_left"], table["belt_right"] = v_left, v_right
    table["yaw_rate"] = (table["v_right"] - table["v_left"]) / table["B"]
    return table


def simulate(fmu, table, h, outputs, **start_values):
    """fmpy.simulate_fmu over the span of the input table with communication step h [s]."""
    return fmpy.simulate_fmu(fmu, start_time=float(table["time"][0]), stop_time=float(table["time"][-1]),
                             output_interval=h, input=table, output=list(outputs),
                             start_values=start_values)


def write_csv(path, columns):
    """Write {header: sequence} as CSV columns (numbers with 8 significant digits)."""
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(columns))
        for row in zip(*columns.values()):
            w.writerow([x if isinstance(x, str) else f"{x:.8g}" for x in row])
    print(f"wrote {path}")
