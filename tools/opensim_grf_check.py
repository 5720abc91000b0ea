#!/usr/bin/env python3
"""OpenSim 4.6 against ``tfa record --grf``: the feet's ground reactions, and Inverse Dynamics on them.

Reads a ``tfa record --mot ep.mot --grf ep_grf.mot`` recording of one episode and

1. at every ``--every``-th instant, sets the coordinates and speeds of ``ep.mot`` in the thesis model,
   realises it to Dynamics and takes each ``HuntCrossleyForce``'s own force on the foot (the negative
   of its ``getRecordValues`` ground entry: force and torque about the ground origin); turns that
   into force, centre of pressure on the ground plane and free torque with the formula of
   ``musculo::motion::ground_reactions`` (s = n × M / F_n, τ = n·M − n·(s × F));
2. writes the instants (the state and OpenSim's reactions there) as ``tests/fixtures/grf/states.csv``,
   the fixture of ``crates/musculo/tests/ground_reactions_opensim.rs`` (tfa's reactions at the same
   states must agree);
3. with ``--states``, reads a ``tfa record --states`` file back as OpenSim states
   (``StatesTrajectory.createFromStatesTable``: every state variable matched by its path);
4. runs OpenSim's InverseDynamicsTool on ``ep.mot`` with ``ep_grf.xml`` as its external loads, and
   without them, and prints the RMS of the pelvis residuals (``pelvis_t{x,y,z}_force``) of both:
   with the feet's forces applied the mean residual is what tfa's recorded forces and OpenSim's
   differentiated, 6-Hz filtered coordinates disagree on (the RMS is dominated by the impacts the
   filter removes from the coordinates but not from the forces); without them it is the body weight.

    tfa record --policy models/policies/complete-opensim --out /tmp/grf/ep.mcap \
        --mot /tmp/grf/ep.mot --grf /tmp/grf/ep_grf.mot --states /tmp/grf/ep_states.sto
    python3 tools/opensim_grf_check.py --mot /tmp/grf/ep.mot --grf /tmp/grf/ep_grf.mot \
        --states /tmp/grf/ep_states.sto --recorded-with "tfa record --policy models/policies/complete-opensim ..."     # ~10 s

Record with OpenSim's own contact loop (``[sim] contact = "simbody"``, e.g. the policy
``models/policies/complete-opensim``) so that the fixture's states need no exception for the
instants where tfa's ``per-sphere`` contact differs.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from opensim_reference import (  # noqa: E402
    MODELS,
    REPO_ROOT,
    FixtureError,
    fmt,
    import_opensim,
    load_model,
    read_storage,
    sha256_of,
    write_csv,
    write_json,
)

SCRIPT_NAME = "tools/opensim_grf_check.py"
OUT_DIR = "tests/fixtures/grf"
FEET = ("foot_r", "foot_l")
LOWPASS_HZ = 6.0
"""Inverse Dynamics' low-pass filter of the coordinates (Hz): OpenSim's usual walking setting."""


def read_mot(path: Path) -> tuple[list[str], list[list[float]]]:
    """Column labels and rows of an OpenSim ``.mot``/``.sto``."""
    table = read_storage(path)
    return table.labels, table.rows


def reaction(force: list[float], moment: list[float]) -> list[float]:
    """Force, CoP on the plane y = 0 and free torque (+Y normal) of a force with ``moment`` about
    the origin; zeros where the normal force is not positive (``ground_reactions``'s rule)."""
    fx, fy, fz = force
    mx, my, mz = moment
    if not fy > 0.0:
        return [0.0] * 9
    # s = n × M / F_n with n = (0, 1, 0): (M_z, 0, −M_x) / F_y
    sx, sz = mz / fy, -mx / fy
    # τ = n·M − n·(s × F); (s × F)_y = s_z F_x − s_x F_z
    tau = my - (sz * fx - sx * fz)
    return [fx, fy, fz, sx, 0.0, sz, 0.0, tau, 0.0]


def opensim_reactions(osim, model, state) -> list[float]:
    """Per foot (``FEET``): force on the foot, CoP and free torque from OpenSim's own contact force."""
    out: list[float] = []
    for name in FEET:
        hc = osim.HuntCrossleyForce.safeDownCast(model.getForceSet().get(name))
        labels = hc.getRecordLabels()
        values = hc.getRecordValues(state)
        ground = {}
        for i in range(labels.getSize()):
            parts = labels.get(i).split(".")
            if len(parts) == 4 and parts[0] == name and parts[1] == "ground":
                ground[(parts[2], parts[3])] = values.get(i)
        try:
            force = [0.0 - ground[("force", a)] for a in "XYZ"]
            moment = [0.0 - ground[("torque", a)] for a in "XYZ"]
        except KeyError:
            raise FixtureError(f"{name}: no ground entry in its record labels") from None
        out += reaction(force, moment)
    return out


def inverse_dynamics_residuals(osim, model_path: Path, mot: Path, xml: Path | None) -> dict:
    """Mean and RMS of the pelvis residuals (moments N·m, forces N) of OpenSim's InverseDynamicsTool on
    ``mot`` (muscles, actuators and the model's own contact forces excluded)."""
    with tempfile.TemporaryDirectory() as tmp:
        # The tool keeps a pointer to the model: hold it here, or Python frees it under the tool.
        model = osim.Model(str(model_path))
        model.initSystem()
        tool = osim.InverseDynamicsTool()
        tool.setModel(model)
        tool.setCoordinatesFileName(str(mot))
        labels, rows = read_mot(mot)
        tool.setStartTime(rows[0][0])
        tool.setEndTime(rows[-1][0])
        tool.setLowpassCutoffFrequency(LOWPASS_HZ)
        if xml is not None:
            tool.setExternalLoadsFileName(str(xml))
        tool.setResultsDir(tmp)
        tool.setOutputGenForceFileName("id.sto")
        # Muscles and actuators are what ID solves for; the model's own contact forces would apply
        # the feet's forces a second time (once from the kinematics, once from the loads file).
        excluded = osim.ArrayStr()
        for name in ("Muscles", "Actuators", *FEET):
            excluded.append(name)
        tool.setExcludedForces(excluded)
        if not tool.run():
            raise FixtureError(f"InverseDynamicsTool failed on {mot}")
        out_labels, out_rows = read_mot(Path(tmp) / "id.sto")
    result = {}
    for axis in ("tilt", "list", "rotation", "tx", "ty", "tz"):
        kind = "force" if axis.startswith("t") and len(axis) == 2 else "moment"
        column = out_labels.index(f"pelvis_{axis}_{kind}")
        values = [r[column] for r in out_rows]
        result[axis] = (
            sum(values) / len(values),
            math.sqrt(sum(v * v for v in values) / len(values)),
        )
    return result


def check_states(osim, model_path: Path, path: Path, labels: list[str], rows: list[list[float]]) -> None:
    """OpenSim reads a ``tfa record --states`` file as a trajectory of full states (every state
    variable matched by its path), and its coordinates are the ``.mot``'s."""
    model = osim.Model(str(model_path))
    model.initSystem()
    try:
        trajectory = osim.StatesTrajectory.createFromStatesTable(model, osim.TimeSeriesTable(str(path)))
    except RuntimeError as err:
        first = (str(err).strip().splitlines() or ["?"])[0]
        raise FixtureError(f"{path}: OpenSim does not read it as states: {first}") from None
    if trajectory.getSize() != len(rows):
        raise FixtureError(f"{path}: {trajectory.getSize()} states, the .mot has {len(rows)} rows")
    cs = model.getCoordinateSet()
    worst = 0.0
    for k in range(0, len(rows), 50):
        state = trajectory.get(k)
        for c, value in zip(labels[1:], rows[k][1:]):
            if not c.endswith("_speed"):
                worst = max(worst, abs(cs.get(c).getValue(state) - value))
    print(f"{path.name}: {trajectory.getSize()} OpenSim states, coordinates as the .mot's to {worst:.1e}")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mot", type=Path, required=True, help="tfa record --mot file")
    parser.add_argument("--grf", type=Path, required=True, help="tfa record --grf file")
    parser.add_argument("--every", type=int, default=25, help="compare every k-th instant")
    parser.add_argument("--states", type=Path, help="tfa record --states file, read back by OpenSim")
    parser.add_argument("--out", type=Path, default=REPO_ROOT / OUT_DIR, help="fixture folder")
    parser.add_argument(
        "--recorded-with", default="", help="the tfa record command, stored in meta.json"
    )
    args = parser.parse_args(argv)
    osim = import_opensim()
    model_path = REPO_ROOT / dict(MODELS)["tfa_amputee"]
    model, state = load_model(osim, model_path)
    labels, rows = read_mot(args.mot)
    grf_labels, grf_rows = read_mot(args.grf)
    # The loads: the initial instant, each step's mean at its middle, the last step's end.
    if len(grf_rows) != len(rows) + 1 or grf_rows[-1][0] != rows[-1][0]:
        raise FixtureError(
            f"{args.grf}: {len(grf_rows)} rows ending at {grf_rows[-1][0] if grf_rows else '-'} s, "
            f"expected {len(rows) + 1} ending at {rows[-1][0] if rows else '-'} s as {args.mot}"
        )
    coordinates = [c for c in labels[1:] if not c.endswith("_speed")]
    cs = model.getCoordinateSet()
    header = ["time"] + [x for c in coordinates for x in (c, f"{c}_speed")]
    header += grf_labels[1:]
    fixture_rows = []
    for k in range(0, len(rows), args.every):
        row = dict(zip(labels, rows[k]))
        for c in coordinates:
            coordinate = cs.get(c)
            if not coordinate.getLocked(state):
                coordinate.setValue(state, row[c], False)
            coordinate.setSpeedValue(state, row[f"{c}_speed"])
        model.realizeDynamics(state)
        theirs = opensim_reactions(osim, model, state)
        values = [row["time"]] + [row[x] for c in coordinates for x in (c, f"{c}_speed")]
        fixture_rows.append([fmt(v) for v in values + theirs])
    loaded = sum(1 for r in fixture_rows if float(r[-17]) > 0.0 or float(r[-8]) > 0.0)
    print(f"{len(fixture_rows)} instants of {args.mot} ({loaded} with a loaded foot)")
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "states.csv", header, fixture_rows)
    write_json(
        args.out / "meta.json",
        {
            "script": SCRIPT_NAME,
            "opensim_version": osim.GetVersion(),
            "model": dict(MODELS)["tfa_amputee"],
            "model_sha256": sha256_of(model_path),
            "source_mot": args.mot.name,
            "recorded_with": args.recorded_with,
            "every": args.every,
            "columns": "state (time, <c>, <c>_speed in the .mot's coordinate order), then OpenSim's "
            "reactions per foot in tfa's --grf columns",
        },
    )
    if args.states is not None:
        check_states(osim, model_path, args.states, labels, rows)
    xml = args.grf.with_suffix(".xml")
    with_loads = inverse_dynamics_residuals(osim, model_path, args.mot, xml)
    without = inverse_dynamics_residuals(osim, model_path, args.mot, None)
    weight = model.getTotalMass(state) * 9.80665
    print(
        f"InverseDynamicsTool, pelvis residual mean / RMS (moments N·m, forces N; body weight "
        f"{weight:.1f} N):"
    )
    for axis in ("tilt", "list", "rotation", "tx", "ty", "tz"):
        (m1, r1), (m0, r0) = with_loads[axis], without[axis]
        print(f"  pelvis_{axis}: with {xml.name} {m1:.1f} / {r1:.1f}, without {m0:.1f} / {r0:.1f}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except FixtureError as err:
        print(f"{SCRIPT_NAME}: {err}", file=sys.stderr)
        sys.exit(1)
