#!/usr/bin/env python3
"""The thesis observation (Table A.1) computed from an OpenSim 4.6 state, and its parity fixture.

Library part (imported by ``opensim_rollout.py``): ``observation_names`` and ``observe`` give the
same 91 values, in the same order, names and units, as tfa's ``gait_env::observation``
(``complete`` layout); ``set_state`` puts a full environment state (coordinates, speeds, muscle
activations and fibre lengths, actuator activations, controls) into an OpenSim state.

Script part: writes ``tests/fixtures/observation/states.csv``, the fixture of
``crates/gait-env/tests/observation_opensim.rs``:

    python3 tools/opensim_observation.py --policy-steps /tmp/ep.csv     # ~5 s

States (one row each):

* ``imitation``: frames of ``data/175-FIX.csv`` (coordinates and speeds from the data) with seeded
  random muscle activations in [0.02, 0.95], fibre lengths at equilibrium scaled by a seeded factor
  in [0.93, 1.07] (so fibre velocities are far from 0), seeded actuator activations and controls;
  two of them with a fast prosthetic-ankle plantarflexion (``FAST_ANKLE_STATES``), where Simbody's
  contact early return cuts the loaded left foot's force;
* ``policy``: instants of a trained policy's episode, read from a ``tfa record --csv`` file (every
  state variable tfa had there, including its muscle states).

Columns: ``source,label``, then the state (``<c>,<c>_speed`` per coordinate in model order,
``<m>_activation,<m>_fiber_length`` per muscle in model order, ``<a>_activation`` per actuator,
``<control>_control`` for the 17 controls), then ``obs_<name>``: OpenSim's 91 values.
"""

from __future__ import annotations

import argparse
import csv
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import opensim_forward as fwd  # noqa: E402
from opensim_reference import (  # noqa: E402
    DATA_PATH,
    REPO_ROOT,
    FixtureError,
    fmt,
    import_opensim,
    load_imitation_data,
    sha256_of,
    write_csv,
    write_json,
)

SCRIPT_NAME = "tools/opensim_observation.py"
OUT_DIR = "tests/fixtures/observation"
SEED = 18
"""Seed of the imitation states' muscle and actuator states."""

IMITATION_FRAMES = (0, 37, 81, 124, 170, 213, 260, 333, 402, 515, 640, 777)
"""Data rows of the imitation states (spread over several gait cycles)."""

FAST_ANKLE_STATES = ((40, "ankle_angle_l", -40.0), (44, "ankle_angle_l", -25.0))
"""(data row, coordinate, speed rad/s): imitation frames (left foot flat on the ground) whose
prosthetic ankle speed is replaced by a fast plantarflexion, so the heel — the first sphere of
``foot_l`` — separates faster than 2/3 m/s (Hunt-Crossley force <= 0 with dissipation 1) while both
toes press: Simbody's HuntCrossleyForce returns early and the foot gets no force; tfa's per-sphere
contact keeps the toes' force."""

POLICY_STEPS = 14
"""Number of policy-episode instants taken, evenly spaced over the episode."""

CONTACT_DIFFERENCE_STATES = 2
"""Policy-episode instants added where Simbody's contact early return changes a foot force."""

# Table A.1 (same constants as gait_env::observation).
OBS_MUSCLES = (
    "abd_r", "add_r", "iliopsoas_r", "glut_max_r", "hamstrings_r", "rect_fem_r", "vasti_r",
    "bifemsh_r", "gastroc_r", "soleus_r", "tib_ant_r", "abd_l", "add_l", "glut_max_l",
    "iliopsoas_l",
)  # fmt: skip
PELVIS_TRANSLATIONS = ("pelvis_tx", "pelvis_ty", "pelvis_tz")
PELVIS_ROTATIONS = ("pelvis_list", "pelvis_rotation", "pelvis_tilt")
RIGHT_LEG = ("hip_adduction_r", "hip_flexion_r", "knee_angle_r", "ankle_angle_r")
LEFT_LEG = ("hip_adduction_l", "hip_flexion_l", "knee_angle_l", "ankle_angle_l")
FEET = (("foot_r", "grf_r"), ("foot_l", "grf_l"))
ACTUATORS = ("knee_actuator", "ankle_actuator")
ACTUATOR_QUANTITIES = ("force", "speed", "control", "power", "activation", "actuation")


def observation_names() -> list[str]:
    """The 91 names of the complete observation, in order (gait_env::observation::obs_names)."""
    names: list[str] = []
    for group in (PELVIS_TRANSLATIONS, PELVIS_ROTATIONS):
        names += list(group) + [f"{c}_speed" for c in group]
    names += [f"{FEET[0][1]}_{a}" for a in "xyz"]
    names += list(RIGHT_LEG) + [f"{c}_speed" for c in RIGHT_LEG]
    names += [f"{FEET[1][1]}_{a}" for a in "xyz"]
    names += list(LEFT_LEG) + [f"{c}_speed" for c in LEFT_LEG]
    names += [f"{a}_{q}" for a in ACTUATORS for q in ACTUATOR_QUANTITIES]
    names += [f"{m}_fiber_{q}" for m in OBS_MUSCLES for q in ("force", "length", "velocity")]
    return names


def control_names(sim: fwd.Sim) -> list[str]:
    """The 17 controls: muscles then coordinate actuators (ForceSet order, like tfa)."""
    muscles, others = fwd.actuator_names(sim)
    return muscles + others


def state_header(sim: fwd.Sim) -> list[str]:
    """State columns shared by the fixture and ``tfa record --csv``."""
    muscles, others = fwd.actuator_names(sim)
    header = []
    for c in sim.coords:
        header += [c, f"{c}_speed"]
    for m in muscles:
        header += [f"{m}_activation", f"{m}_fiber_length"]
    header += [f"{a}_activation" for a in others]
    header += [f"{u}_control" for u in control_names(sim)]
    return header


def set_state(osim, sim: fwd.Sim, state, values: dict[str, float], where: str) -> None:
    """Coordinates, speeds, muscle and actuator states and controls from ``values`` (column names
    of ``state_header``); nothing is equilibrated or clamped."""
    try:
        cs = sim.model.getCoordinateSet()
        for name in sim.coords:
            coord = cs.get(name)
            value = values[name]
            if coord.getLocked(state) and coord.getValue(state) != value:
                raise FixtureError(
                    f"{where}: locked coordinate '{name}' = {value!r} differs from its locked "
                    f"value {coord.getValue(state)!r}"
                )
            coord.setValue(state, value, False)
            coord.setSpeedValue(state, values[f"{name}_speed"])
        for m in sim.muscles:
            m.setActivation(state, values[f"{m.getName()}_activation"])
            m.setStateVariableValue(state, "fiber_length", values[f"{m.getName()}_fiber_length"])
        _, others = fwd.actuator_names(sim)
        for a in others:
            actuator = sim.model.getActuators().get(a)
            actuator.setStateVariableValue(state, "activation", values[f"{a}_activation"])
        fwd.set_controls(osim, sim, [values[f"{u}_control"] for u in control_names(sim)])
    except KeyError as err:
        raise FixtureError(f"{where}: no column {err}") from None


def observe(osim, sim: fwd.Sim, state) -> list[float]:
    """The 91 values of the complete observation at ``state`` (realised to Dynamics here)."""
    model = sim.model
    model.realizeDynamics(state)
    cs = model.getCoordinateSet()
    out: list[float] = []

    def coordinates(names):
        out.extend(cs.get(c).getValue(state) for c in names)
        out.extend(cs.get(c).getSpeedValue(state) for c in names)

    coordinates(PELVIS_TRANSLATIONS)
    coordinates(PELVIS_ROTATIONS)
    out.extend(fwd.grf_on_foot(osim, model, state, FEET[0][0]))
    coordinates(RIGHT_LEG)
    out.extend(fwd.grf_on_foot(osim, model, state, FEET[1][0]))
    coordinates(LEFT_LEG)
    for a in ACTUATORS:
        actuator = model.getActuators().get(a)
        scalar = osim.ScalarActuator.safeDownCast(actuator)
        force = scalar.getActuation(state)
        out += [
            force,
            scalar.getSpeed(state),
            scalar.getControl(state),
            scalar.getPower(state),
            actuator.getStateVariableValue(state, "activation"),
            force,
        ]
    muscles = model.getMuscles()
    for name in OBS_MUSCLES:
        m = muscles.get(name)
        out += [m.getFiberForce(state), m.getFiberLength(state), m.getFiberVelocity(state)]
    return out


def read_steps_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header and rows of a ``tfa record --csv`` file (one-line errors naming file and line)."""
    if not path.is_file():
        raise FixtureError(f"{path}: file not found (expected a `tfa record --csv` file)")
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        try:
            header = next(reader)
        except StopIteration:
            raise FixtureError(f"{path}:1: empty file, expected a header row") from None
        rows = []
        for line, fields in enumerate(reader, start=2):
            if len(fields) != len(header):
                raise FixtureError(f"{path}:{line}: {len(fields)} fields, expected {len(header)}")
            rows.append(dict(zip(header, fields)))
    return header, rows


def number(row: dict[str, str], name: str, where: str) -> float:
    """A numeric field, or a one-line error naming it."""
    text = row.get(name)
    if text is None:
        raise FixtureError(f"{where}: no column '{name}'")
    try:
        return float(text)
    except ValueError:
        raise FixtureError(f"{where}: column '{name}' = '{text}', expected a number") from None


def imitation_states(osim, sim: fwd.Sim, rng: random.Random) -> list[tuple[str, dict[str, float]]]:
    """Imitation frames with seeded, non-equilibrium muscle states."""
    data = load_imitation_data(REPO_ROOT / DATA_PATH, sim.coords)
    muscles, others = fwd.actuator_names(sim)
    states = []
    frames = [(row, None, None) for row in IMITATION_FRAMES] + list(FAST_ANKLE_STATES)
    for row, fast, speed in frames:
        values = {}
        for c in sim.coords:
            values[c] = data.values[c][row]
            values[f"{c}_speed"] = data.speeds[c][row]
        if fast is not None:
            values[f"{fast}_speed"] = speed
        state = sim.state
        cs = sim.model.getCoordinateSet()
        for c in sim.coords:
            cs.get(c).setValue(state, values[c], False)
            cs.get(c).setSpeedValue(state, values[f"{c}_speed"])
        for m in sim.muscles:
            m.setActivation(state, rng.uniform(0.02, 0.95))
        sim.model.equilibrateMuscles(state)
        for m in sim.muscles:
            values[f"{m.getName()}_activation"] = m.getActivation(state)
            values[f"{m.getName()}_fiber_length"] = m.getFiberLength(state) * rng.uniform(0.93, 1.07)
        for a in others:
            values[f"{a}_activation"] = rng.uniform(-0.9, 0.9)
        for u in muscles:
            values[f"{u}_control"] = rng.uniform(0.01, 1.0)
        for a in others:
            values[f"{a}_control"] = rng.uniform(-1.0, 1.0)
        label = f"frame {row}" + (f" {fast}_speed {speed}" if fast is not None else "")
        states.append((label, values))
    return states


def policy_states(osim, sim: fwd.Sim, path: Path) -> list[tuple[str, dict[str, float]]]:
    """Evenly spaced instants of the first episode of a ``tfa record --csv`` file, plus up to
    ``CONTACT_DIFFERENCE_STATES`` instants where OpenSim's foot force differs from the one in the
    file (recorded with tfa's per-sphere contact: Simbody's early return fires there)."""
    _, rows = read_steps_csv(path)
    rows = [r for r in rows if r.get("episode") == "0"]
    if len(rows) < POLICY_STEPS:
        raise FixtureError(f"{path}: episode 0 has {len(rows)} rows, expected ≥ {POLICY_STEPS}")
    header = state_header(sim)
    picks = [round(k * (len(rows) - 1) / (POLICY_STEPS - 1)) for k in range(POLICY_STEPS)]
    grf = [i for i, n in enumerate(observation_names()) if n.startswith("grf_")]
    for k, row in enumerate(rows):
        if len(picks) == POLICY_STEPS + CONTACT_DIFFERENCE_STATES:
            break
        values = {c: number(row, c, f"{path}:{k + 2}") for c in header}
        set_state(osim, sim, sim.state, values, f"{path}:{k + 2}")
        obs = observe(osim, sim, sim.state)
        names = observation_names()
        recorded = [number(row, f"obs_{names[i]}", f"{path}:{k + 2}") for i in grf]
        if k not in picks and any(
            abs(obs[i] - r) > 1e-4 * max(abs(obs[i]), 1.0) for i, r in zip(grf, recorded)
        ):
            picks.append(k)
    out = []
    for k in picks:
        where = f"{path}:{k + 2}"
        out.append((f"step {rows[k]['step']}", {c: number(rows[k], c, where) for c in header}))
    return out


def main(argv: list[str]) -> int:
    """Write the observation-parity fixture; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy-steps", type=Path, required=True,
                        help="a `tfa record --csv` file of a trained policy's episode")
    args = parser.parse_args(argv[1:])
    try:
        osim = import_opensim()
        sim, _, _ = fwd.build(osim, "contact")
        rng = random.Random(SEED)
        states = [("imitation", *s) for s in imitation_states(osim, sim, rng)]
        states += [("policy", *s) for s in policy_states(osim, sim, args.policy_steps)]
        header = ["source", "label"] + state_header(sim) + [f"obs_{n}" for n in observation_names()]
        rows = []
        for source, label, values in states:
            set_state(osim, sim, sim.state, values, f"{source} {label}")
            obs = observe(osim, sim, sim.state)
            rows.append([source, label] + [fmt(values[c]) for c in state_header(sim)]
                        + [fmt(v) for v in obs])
        out_dir = REPO_ROOT / OUT_DIR
        out_dir.mkdir(parents=True, exist_ok=True)
        write_csv(out_dir / "states.csv", header, rows)
        write_json(out_dir / "states.meta.json", {
            "script": SCRIPT_NAME,
            "opensim_version": osim.GetVersion(),
            "model_file": fwd.MODEL_FILE,
            "model_sha256": sha256_of(REPO_ROOT / fwd.MODEL_FILE),
            "data_file": DATA_PATH,
            "data_sha256": sha256_of(REPO_ROOT / DATA_PATH),
            "policy_steps_file": str(args.policy_steps),
            "policy_steps_sha256": sha256_of(args.policy_steps),
            "seed": SEED,
            "imitation_frames": list(IMITATION_FRAMES),
            "fast_ankle_states": [list(s) for s in FAST_ANKLE_STATES],
            "states": len(rows),
            "definition": "per state: coordinates/speeds set with setValue(enforceConstraints="
            "false), Thelen activation and fiber_length state variables and the actuators' "
            "activation state set, PrescribedController constants = the controls; realised to "
            "Dynamics; obs_* = thesis Table A.1 (gait_env::observation, complete layout): GRF = "
            "force of the ground on the foot (negated HuntCrossleyForce ground record), actuator "
            "force = actuation = getActuation, speed = getSpeed, control = getControl, power = "
            "getPower; muscle fibre force/length/velocity = getFiberForce/getFiberLength/"
            "getFiberVelocity (N, m, m/s)",
        })
        print(f"wrote {OUT_DIR}/states.csv ({len(rows)} states)")
    except FixtureError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
