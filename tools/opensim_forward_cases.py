"""The seeded forward-case family of ``opensim_forward.py`` (``cases``, ``select-policy-states``).

Run through the main script:

    python3 tools/opensim_forward.py cases
    python3 tools/opensim_forward.py select-policy-states /tmp/ep1.mot /tmp/ep2.mot ...

``cases`` writes ``tests/fixtures/forward/cases/``: one 300-ms OpenSim run per case from a start
state (coordinates and speeds of all 17 coordinates) under seeded random excitations, with the
same osim-rl semantics, columns and conventions as ``contact.csv``. Start states are

* imitation frames of ``data/175-FIX.csv`` at gait events found from the kinematics (heel strike,
  mid-stance, push-off, mid-swing of each foot; events after Zeni et al. 2008), and
* states of a trained policy's episodes, read from the committed
  ``policy_start_states.csv`` (written by ``select-policy-states`` from ``tfa record --mot``
  files; the policy run itself is not committed).

Per case: ``<case>.csv`` (row 0 = start state), ``<case>_controls.csv``; one index ``cases.csv``
with the per-foot GRF impulses, and ``cases.meta.json``. Re-runs are byte-identical except for
the wall times in ``cases.meta.json``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import pickle
import re
import resource
import time
from dataclasses import dataclass
from pathlib import Path

import opensim_forward as fwd
from opensim_reference import (
    DATA_PATH,
    REPO_ROOT,
    FixtureError,
    fmt,
    load_imitation_data,
    read_storage,
    write_csv,
    write_json,
)

CASES_DIR = "tests/fixtures/forward/cases"
"""Output directory of the family, relative to the repository root."""

POLICY_STATES_FILE = "tests/fixtures/forward/cases/policy_start_states.csv"
"""Committed start states taken from trained-policy episodes (input of ``cases``)."""

ACCURACIES = (1e-7, 1e-6, 1e-5)
"""Integrator accuracies tried in order; a looser one only if OpenSim throws."""

FINE_DT_S = 0.0005
"""Sampling step of the separate impulse run (s): 20 samples per control step."""

SEED_BASE = 1400
"""Excitation seed of case i (0-based, index order) is SEED_BASE + i."""

SEED_RETRY_STRIDE = 100
"""If a case's run exceeds CPU_LIMIT_S, it is re-drawn with seed + SEED_RETRY_STRIDE."""

MAX_SEED_RETRIES = 1
"""Re-draws per case; a case whose every draw runs out of CPU time is dropped (listed in the
meta's ``dropped_cases``)."""

CPU_LIMIT_S = 90
"""CPU-time limit of one OpenSim run (s); a normal 300-ms run needs about 5-10 s."""

FEET = {"r": ("r_heel", ("r_toe1", "r_toe2")), "l": ("l_heel", ("l_toe1", "l_toe2"))}
"""Contact spheres of each foot: (heel, toes). r = intact (foot_r), l = prosthesis (foot_l)."""

IMITATION_EVENTS = ("heel_strike", "mid_stance", "push_off", "mid_swing")
"""Gait events that start an imitation case, for each foot."""

IMITATION_CYCLES = {"r": (1, 6), "l": (3, 8)}
"""0-based complete gait cycles of each foot whose events are used (spread over the file)."""

EVENT_WINDOW = 15
"""Half-width (frames) of the window in which a Zeni extremum must be the extreme value."""

POLICY_CRITERIA = (
    ("r_toe_slide", (1.0, 0.75, 0.5)),
    ("r_touchdown", (1.0, 0.75)),
    ("l_touchdown", (1.0, 0.75)),
    ("knee_l_limit", (1.0, 0.75)),
    ("ankle_l_limit", (1.0, 0.75)),
)
"""Selection criteria for policy states and the score quantiles picked for each (1.0 = the most
extreme state, 0.75 = a state at the upper quartile of that criterion's scores)."""

LIMIT_CRITERIA = (("knee_angle_l", "knee_l_limit"), ("ankle_angle_l", "ankle_l_limit"))
"""Prosthesis coordinates whose CoordinateLimitForce limits the policy states probe."""

POLICY_MIN_GAP_STEPS = 5
"""Two selected policy states of one episode are at least this many steps apart."""

TOE_CONTACT_DEPTH_M = 0.0005
"""A toe sphere counts as in contact for the slide criterion beyond this penetration (m)."""


def step_time(k: int) -> float:
    """Step boundary k (s)."""
    return fwd.step_time(k)


# --------------------------------------------------------------------------- state and kinematics


@dataclass
class StartState:
    """One case's start: coordinate values and speeds by name, and where it came from."""

    case: str
    source: str  # "imitation" or "policy"
    values: dict[str, float]
    speeds: dict[str, float]
    frame: int | None = None
    policy_seed: int | None = None
    episode: int | None = None
    step: int | None = None
    criterion: str = ""
    score: float | None = None


def contact_spheres(osim, model) -> dict[str, tuple]:
    """name -> (frame, location in frame, radius) of every ContactSphere."""
    out = {}
    geometry = model.getContactGeometrySet()
    for i in range(geometry.getSize()):
        g = geometry.get(i)
        sphere = osim.ContactSphere.safeDownCast(g)
        if sphere is not None:
            out[g.getName()] = (g.getFrame(), g.get_location(), sphere.getRadius())
    for heel, toes in FEET.values():
        for name in (heel, *toes):
            if name not in out:
                raise FixtureError(f"{fwd.MODEL_FILE}: contact sphere '{name}' not found")
    return out


def apply_state(sim: fwd.Sim, values: dict[str, float], speeds: dict[str, float], where: str):
    """Set every coordinate value and speed (no constraint enforcement, no clamping)."""
    cs = sim.model.getCoordinateSet()
    for name in sim.coords:
        coord = cs.get(name)
        value, speed = values[name], speeds[name]
        if coord.getLocked(sim.state) and coord.getValue(sim.state) != value:
            raise FixtureError(
                f"{where}: locked coordinate '{name}' = {value!r} differs from its locked "
                f"value {coord.getValue(sim.state)!r}"
            )
        coord.setValue(sim.state, value, False)
        coord.setSpeedValue(sim.state, speed)


def sphere_kinematics(spheres: dict, state) -> dict[str, tuple[float, float, float, float]]:
    """name -> (penetration depth m, contact-point vx, vy, vz m/s) at a velocity-realised state.

    The half-space is y = 0 (normal +y); the contact point is the sphere's lowest point, whose
    velocity is v_centre + omega x (0, -r, 0).
    """
    out = {}
    for name, (frame, location, radius) in spheres.items():
        p = frame.findStationLocationInGround(state, location)
        v = frame.findStationVelocityInGround(state, location)
        w = frame.getVelocityInGround(state).get(0)
        out[name] = (
            radius - p.get(1),
            v.get(0) + w.get(2) * radius,
            v.get(1),
            v.get(2) - w.get(0) * radius,
        )
    return out


# --------------------------------------------------------------------------- imitation start states


def imitation_events(osim, sim: fwd.Sim, data) -> dict[str, dict[str, list[int]]]:
    """Per foot, per event, the frame of each complete gait cycle.

    Heel strike and toe-off follow Zeni, Richards & Higginson (2008, Gait & Posture 27:710-714):
    heel strike at a maximum of the heel's fore-aft position relative to the pelvis, toe-off at a
    minimum of the toes' relative position (sphere centres, ground x). Mid-stance is halfway from
    heel strike to toe-off, push-off 85 % of the way, mid-swing halfway from toe-off to the next
    heel strike.
    """
    spheres = contact_spheres(osim, sim.model)
    pelvis = sim.model.getBodySet().get("pelvis")
    rel: dict[str, tuple[list[float], list[float]]] = {f: ([], []) for f in FEET}
    for frame in range(data.num_frames):
        values = {c: data.values[c][frame] for c in sim.coords}
        speeds = {c: data.speeds[c][frame] for c in sim.coords}
        apply_state(sim, values, speeds, f"{data.path}:{frame + 2}")
        sim.model.realizePosition(sim.state)
        px = pelvis.getPositionInGround(sim.state).get(0)
        for foot, (heel, toes) in FEET.items():
            hx = _centre_x(spheres[heel], sim.state)
            tx = sum(_centre_x(spheres[t], sim.state) for t in toes) / len(toes)
            rel[foot][0].append(hx - px)
            rel[foot][1].append(tx - px)
    events: dict[str, dict[str, list[int]]] = {}
    for foot, (heel_rel, toe_rel) in rel.items():
        strikes = _extrema(heel_rel, maximum=True)
        offs = _extrema(toe_rel, maximum=False)
        per = {e: [] for e in IMITATION_EVENTS}
        for hs, next_hs in zip(strikes, strikes[1:]):
            to = [t for t in offs if hs < t < next_hs]
            if len(to) != 1:
                raise FixtureError(
                    f"{data.path}: foot {foot}: {len(to)} toe-offs between heel strikes at frames "
                    f"{hs} and {next_hs}, expected 1"
                )
            to = to[0]
            per["heel_strike"].append(hs)
            per["mid_stance"].append(hs + round(0.5 * (to - hs)))
            per["push_off"].append(hs + round(0.85 * (to - hs)))
            per["mid_swing"].append(to + round(0.5 * (next_hs - to)))
        events[foot] = per
    return events


def _centre_x(sphere: tuple, state) -> float:
    frame, location, _ = sphere
    return frame.findStationLocationInGround(state, location).get(0)


def _extrema(series: list[float], maximum: bool) -> list[int]:
    """Indices that are the strict extreme of their +-EVENT_WINDOW neighbourhood."""
    sign = 1.0 if maximum else -1.0
    out = []
    for i in range(EVENT_WINDOW, len(series) - EVENT_WINDOW):
        window = [sign * v for v in series[i - EVENT_WINDOW : i + EVENT_WINDOW + 1]]
        centre = sign * series[i]
        if centre == max(window) and window.count(centre) == 1:
            out.append(i)
    return out


def imitation_start_states(osim, sim: fwd.Sim, data) -> list[StartState]:
    """The imitation cases: each foot's four events in its ``IMITATION_CYCLES``."""
    events = imitation_events(osim, sim, data)
    starts = []
    for foot, cycles in IMITATION_CYCLES.items():
        for cycle in cycles:
            for event in IMITATION_EVENTS:
                frames = events[foot][event]
                if cycle >= len(frames):
                    raise FixtureError(
                        f"{data.path}: foot {foot} has {len(frames)} complete cycles, cycle "
                        f"{cycle} requested"
                    )
                frame = frames[cycle]
                starts.append(
                    StartState(
                        case=f"imit_f{frame:04d}_{foot}_{event}",
                        source="imitation",
                        values={c: data.values[c][frame] for c in sim.coords},
                        speeds={c: data.speeds[c][frame] for c in sim.coords},
                        frame=frame,
                        criterion=f"{foot}_{event} of gait cycle {cycle}",
                    )
                )
    return sorted(starts, key=lambda s: (s.frame, s.case))


# --------------------------------------------------------------------------- policy start states


def read_mot(path: Path, coords: list[str]) -> list[tuple[int, list[dict], list[dict]]]:
    """Episodes of a ``tfa record --mot`` file: (episode, values per step, speeds per step).

    ``tfa record --episodes N --mot ep.mot`` writes one file per episode (``ep.0.mot``, ``ep.1.mot``,
    …; ``ep.mot`` itself for one episode): the episode number is the one in the name. A file of an
    older ``tfa record`` holds the episodes one after another, each starting at pelvis_tx = 0
    exactly (``start_at_origin``), which is how those are split.
    """
    named = re.fullmatch(r".*\.(\d+)\.mot", path.name)
    first_episode = int(named.group(1)) if named else 0
    table = read_storage(path)
    if "inDegrees=no" not in table.header:
        raise FixtureError(f"{path}: expected 'inDegrees=no' (radians) in the header")
    for name in coords + [f"{c}_speed" for c in coords]:
        if name not in table.labels:
            raise FixtureError(f"{path}:{table.labels_line}: missing column '{name}'")
    col = {label: i for i, label in enumerate(table.labels)}
    episodes: list[tuple[int, list[dict], list[dict]]] = []
    for numbers in table.rows:
        values = {c: numbers[col[c]] for c in coords}
        speeds = {c: numbers[col[f"{c}_speed"]] for c in coords}
        if not episodes or values["pelvis_tx"] == 0.0:
            episodes.append((first_episode + len(episodes), [], []))
        episodes[-1][1].append(values)
        episodes[-1][2].append(speeds)
    if not episodes:
        raise FixtureError(f"{path}: no data rows")
    return episodes


def limit_score(q_deg: float, qdot: float, upper: float, lower: float, transition: float):
    """Speed (rad/s) into the nearer limit if within one transition of it or beyond, else None."""
    if q_deg > upper - transition and qdot > 0.0:
        return qdot
    if q_deg < lower + transition and qdot < 0.0:
        return -qdot
    return None


def policy_candidates(osim, sim: fwd.Sim, mot_paths: list[tuple[int, Path]]) -> list[dict]:
    """Score every step of every episode against every criterion."""
    spheres = contact_spheres(osim, sim.model)
    limits = {}
    fs = sim.model.getForceSet()
    limit_forces = ("KneeLimit_l", "AnkleLimit_l")
    for name, (coord, _) in zip(limit_forces, LIMIT_CRITERIA):
        force = osim.CoordinateLimitForce.safeDownCast(fs.get(name))
        if force.get_coordinate() != coord:
            raise FixtureError(f"{fwd.MODEL_FILE}: {name} acts on {force.get_coordinate()}")
        limits[coord] = (force.getUpperLimit(), force.getLowerLimit(), force.get_transition())
    candidates = []
    for seed, path in mot_paths:
        for episode, values, speeds in read_mot(path, sim.coords):
            kin = []
            for k in range(len(values)):
                apply_state(sim, values[k], speeds[k], f"{path}: episode {episode} step {k}")
                sim.model.realizeVelocity(sim.state)
                kin.append(sphere_kinematics(spheres, sim.state))
            # Step 0 is an imitation frame (the env's reset), not a policy state.
            for k in range(1, len(values)):
                scores = {}
                heel, toes = FEET["r"]
                here = kin[k]
                toe_slide = [
                    math.hypot(here[t][1], here[t][3])
                    for t in toes
                    if here[t][0] > TOE_CONTACT_DEPTH_M
                ]
                if here[heel][0] <= 0.0 and toe_slide:
                    scores["r_toe_slide"] = max(toe_slide)
                if k + 1 < len(values):
                    for foot, (heel, toes) in FEET.items():
                        names = (heel, *toes)
                        if all(here[n][0] <= 0.0 for n in names) and any(
                            kin[k + 1][n][0] > 0.0 for n in names
                        ):
                            scores[f"{foot}_touchdown"] = -min(here[n][2] for n in names)
                for coord, key in LIMIT_CRITERIA:
                    q_deg = math.degrees(values[k][coord])
                    s = limit_score(q_deg, speeds[k][coord], *limits[coord])
                    if s is not None:
                        scores[key] = s
                for criterion, score in scores.items():
                    candidates.append(
                        {
                            "criterion": criterion,
                            "score": score,
                            "seed": seed,
                            "episode": episode,
                            "step": k,
                            "values": values[k],
                            "speeds": speeds[k],
                        }
                    )
    return candidates


def select_policy_states(candidates: list[dict]) -> list[StartState]:
    """Per criterion (in order) and quantile, the state whose score is nearest that quantile.

    A state may not lie within POLICY_MIN_GAP_STEPS of one already chosen in the same episode;
    states of an episode not yet used by this criterion are preferred.
    """
    chosen: list[dict] = []

    def clashes(c: dict) -> bool:
        return any(
            o["seed"] == c["seed"]
            and o["episode"] == c["episode"]
            and abs(o["step"] - c["step"]) < POLICY_MIN_GAP_STEPS
            for o in chosen
        )

    for criterion, quantiles in POLICY_CRITERIA:
        ranked = sorted(
            (c for c in candidates if c["criterion"] == criterion),
            key=lambda c: (c["score"], c["seed"], c["episode"], c["step"]),
        )
        if len(ranked) < 2 * len(quantiles):
            raise FixtureError(
                f"policy episodes: only {len(ranked)} states meet '{criterion}', at least "
                f"{2 * len(quantiles)} wanted (record more episodes)"
            )
        used_episodes: set[tuple[int, int]] = set()
        for q in quantiles:
            target = ranked[round(q * (len(ranked) - 1))]["score"]
            free = [c for c in ranked if not clashes(c)]
            fresh = [c for c in free if (c["seed"], c["episode"]) not in used_episodes]
            pool = fresh or free
            if not pool:
                raise FixtureError(f"policy episodes: no free state left for '{criterion}'")
            best = min(pool, key=lambda c: (abs(c["score"] - target), -c["score"]))
            chosen.append(best)
            used_episodes.add((best["seed"], best["episode"]))
    return [
        StartState(
            case=f"policy_s{c['seed']}e{c['episode']}k{c['step']:03d}_{c['criterion']}",
            source="policy",
            values=c["values"],
            speeds=c["speeds"],
            policy_seed=c["seed"],
            episode=c["episode"],
            step=c["step"],
            criterion=c["criterion"],
            score=c["score"],
        )
        for c in chosen
    ]


def policy_states_header(coords: list[str]) -> list[str]:
    """Columns of ``policy_start_states.csv``."""
    header = ["case", "policy_seed", "episode", "step", "criterion", "score"]
    for c in coords:
        header += [c, f"{c}_speed"]
    return header


def write_policy_states(
    sim: fwd.Sim, starts: list[StartState], sources: list[dict], policy: dict
) -> None:
    """``policy_start_states.csv`` + meta (the committed input of ``cases``)."""
    out = REPO_ROOT / POLICY_STATES_FILE
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for s in starts:
        row = [s.case, str(s.policy_seed), str(s.episode), str(s.step), s.criterion, fmt(s.score)]
        for c in sim.coords:
            row += [fmt(s.values[c]), fmt(s.speeds[c])]
        rows.append(row)
    write_csv(out, policy_states_header(sim.coords), rows)
    write_json(
        out.with_suffix(".meta.json"),
        {
            "script": f"{fwd.SCRIPT_NAME} select-policy-states",
            "sources": sources,
            "policy": policy,
            "recorded_with": "tfa record --policy <run> --episodes 3 --seed S --out /tmp/epS.mcap "
            "--mot /tmp/epS.mot (one file per episode since session 14: /tmp/epS.K.mot), run in the repository root (env config configs/env.toml); "
            "S = policy_seed. The run (a short thesis-config PPO training) is not committed",
            "columns": "case; policy_seed (tfa record --seed); episode (0-based within that "
            "recording); step (0-based control step within the episode; step 0 = env reset, "
            "never chosen); criterion; score (see criteria); then per coordinate (model order) "
            "<c>,<c>_speed (rad, m, rad/s, m/s; the .mot values exactly)",
            "criteria": {
                "r_toe_slide": "intact heel sphere not penetrating, a toe sphere penetrating > "
                f"{TOE_CONTACT_DEPTH_M} m; score = largest horizontal speed of a penetrating "
                "toe sphere's lowest point (m/s)",
                "r_touchdown / l_touchdown": "no sphere of that foot penetrating at this step, "
                "one penetrating at the next; score = fastest downward speed of the foot's "
                "sphere lowest points (m/s)",
                "knee_l_limit / ankle_l_limit": "coordinate within one CoordinateLimitForce "
                "transition (10 deg) of a limit or beyond it, moving towards it; score = speed "
                "into the limit (rad/s)",
            },
            "selection": f"per criterion the state nearest each score quantile of "
            f"{dict(POLICY_CRITERIA)} (1.0 = the most extreme), preferring episodes not yet used "
            f"by that criterion; any two chosen states of one episode >= {POLICY_MIN_GAP_STEPS} "
            "steps apart",
        },
    )


def read_policy_states(coords: list[str]) -> list[StartState]:
    """The committed policy start states."""
    path = REPO_ROOT / POLICY_STATES_FILE
    if not path.is_file():
        raise FixtureError(
            f"{path}: file not found (write it with '{fwd.SCRIPT_NAME} select-policy-states')"
        )
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    header = policy_states_header(coords)
    if not rows or rows[0] != header:
        raise FixtureError(f"{path}:1: header differs from the expected {','.join(header[:8])},...")
    starts = []
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise FixtureError(f"{path}:{line_no}: {len(row)} fields, expected {len(header)}")
        try:
            numbers = [float(x) for x in row[5:]]
            ints = [int(x) for x in row[1:4]]
        except ValueError:
            raise FixtureError(f"{path}:{line_no}: a numeric field is not a number") from None
        if not all(math.isfinite(x) for x in numbers):
            raise FixtureError(f"{path}:{line_no}: a numeric field is not finite")
        starts.append(
            StartState(
                case=row[0],
                source="policy",
                values={c: numbers[1 + 2 * i] for i, c in enumerate(coords)},
                speeds={c: numbers[2 + 2 * i] for i, c in enumerate(coords)},
                policy_seed=ints[0],
                episode=ints[1],
                step=ints[2],
                criterion=row[4],
                score=numbers[0],
            )
        )
    if not starts:
        raise FixtureError(f"{path}: no states")
    return starts


# --------------------------------------------------------------------------- excitations


def excitations(rng, kind: str, n_muscles: int, n_actuators: int) -> list[list[float]]:
    """30 rows of controls (muscles then actuators) drawn from ``rng``.

    iid:    every entry uniform, muscles in [0.01, 1], actuators in [-1, 1].
    smooth: per control, offset + sum of 3 sinusoids evaluated at the step start t_k, clipped to
            the same ranges; muscles offset U[0.1, 0.6], amplitudes U[0, 0.25]; actuators offset
            U[-0.3, 0.3], amplitudes U[0, 0.4]; frequencies U[0.5, 5] Hz, phases U[0, 2 pi).
    """
    n = n_muscles + n_actuators
    if kind == "iid":
        muscles = rng.uniform(0.01, 1.0, size=(fwd.NUM_STEPS, n_muscles))
        actuators = rng.uniform(-1.0, 1.0, size=(fwd.NUM_STEPS, n_actuators))
        return [
            [float(x) for x in muscles[k]] + [float(x) for x in actuators[k]]
            for k in range(fwd.NUM_STEPS)
        ]
    if kind != "smooth":
        raise FixtureError(f"internal error: unknown excitation kind '{kind}'")
    is_muscle = [j < n_muscles for j in range(n)]
    offsets = [
        float(rng.uniform(0.1, 0.6)) if m else float(rng.uniform(-0.3, 0.3)) for m in is_muscle
    ]
    amps = [[float(a) for a in rng.uniform(0.0, 0.25 if m else 0.4, size=3)] for m in is_muscle]
    freqs = [[float(f) for f in rng.uniform(0.5, 5.0, size=3)] for _ in range(n)]
    phases = [[float(p) for p in rng.uniform(0.0, 2.0 * math.pi, size=3)] for _ in range(n)]
    rows = []
    for k in range(fwd.NUM_STEPS):
        t = step_time(k)
        row = []
        for j in range(n):
            u = offsets[j] + sum(
                a * math.sin(2.0 * math.pi * f * t + p)
                for a, f, p in zip(amps[j], freqs[j], phases[j])
            )
            lo, hi = (0.01, 1.0) if is_muscle[j] else (-1.0, 1.0)
            row.append(min(max(u, lo), hi))
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- simulation


def simulate(osim, start: StartState, schedule, accuracy: float, sample_dt: float | None):
    """One osim-rl run from ``start``.

    With ``sample_dt`` None: rows at every step boundary (the case CSV). Otherwise the Manager
    also stops every ``sample_dt`` inside the steps and only (t, grf_r, grf_l) samples are kept,
    for the impulses. Returns (header, rows, samples, wall seconds, total mass).
    """
    sim, _, _ = fwd.build(osim, "contact")
    sim.state.setTime(0.0)
    apply_state(sim, start.values, start.speeds, f"case {start.case}")
    sim.model.equilibrateMuscles(sim.state)
    sim.model.realizeDynamics(sim.state)
    mass = sim.model.getTotalMass(sim.state)
    header = fwd.record_header(sim, True)
    manager = osim.Manager(sim.model)
    manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
    manager.setIntegratorAccuracy(accuracy)
    manager.initialize(sim.state)
    state = sim.state

    def grf_sample(s):
        sim.model.realizeDynamics(s)
        return (
            s.getTime(),
            fwd.grf_on_foot(osim, sim.model, s, "foot_r"),
            fwd.grf_on_foot(osim, sim.model, s, "foot_l"),
        )

    rows, samples = [], []
    if sample_dt is None:
        rows.append(fwd.record_row(osim, sim, state, True))
    else:
        samples.append(grf_sample(state))
    per_step = 0 if sample_dt is None else round(fwd.CONTROL_STEP_S / sample_dt)
    start_clock = time.perf_counter()
    for k in range(fwd.NUM_STEPS):
        fwd.set_controls(osim, sim, schedule[k])
        for j in range(1, per_step):
            state = manager.integrate(k * fwd.CONTROL_STEP_S + j * sample_dt)
            samples.append(grf_sample(state))
        state = manager.integrate(step_time(k + 1))
        if state.getTime() != step_time(k + 1):
            raise FixtureError(
                f"{start.case}: Manager stopped at t = {state.getTime()!r}, expected "
                f"{step_time(k + 1)!r}"
            )
        if sample_dt is None:
            rows.append(fwd.record_row(osim, sim, state, True))
        else:
            samples.append(grf_sample(state))
    wall = time.perf_counter() - start_clock
    return header, rows, samples, wall, mass


def impulses(samples) -> list[float]:
    """Trapezoidal impulse (N s) of grf_r x,y,z then grf_l x,y,z over (t, grf_r, grf_l) samples."""
    out = [0.0] * 6
    for (t0, r0, l0), (t1, r1, l1) in zip(samples, samples[1:]):
        h = t1 - t0
        for a in range(3):
            out[a] += 0.5 * h * (r0[a] + r1[a])
            out[3 + a] += 0.5 * h * (l0[a] + l1[a])
    return out


class OutOfCpuTime(Exception):
    """A run exceeded ``CPU_LIMIT_S`` (OpenSim's step size collapsed; see ``run_in_child``)."""


def run_in_child(fn):
    """``fn()`` in a forked child limited to ``CPU_LIMIT_S`` of CPU time; (result, CPU seconds).

    Some runs make RungeKuttaMerson crawl at steps far below a microsecond: with Simbody's early
    return in ``HuntCrossleyForceImpl::calcForce``, a foot whose first penetrating sphere is at
    f = 0 switches its whole force on and off, a chattering (sliding-mode) discontinuity. In a
    test, accuracy 1e-6, a minimum step size of 1e-8 s and an internal step limit did not stop
    it (20 us of simulated time took minutes), so the child is killed (SIGXCPU) instead. CPU
    time, not wall time, so the outcome does not depend on the machine's load.
    """
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_end)
        resource.setrlimit(resource.RLIMIT_CPU, (CPU_LIMIT_S, CPU_LIMIT_S + 5))
        try:
            outcome = ("ok", fn())
        except RuntimeError as err:
            first_line = str(err).strip().splitlines()[0] if str(err).strip() else "?"
            outcome = ("opensim", first_line)
        except FixtureError as err:
            outcome = ("fixture", str(err))
        with os.fdopen(write_end, "wb") as out:
            pickle.dump(outcome, out)
        os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as inp:
        payload = inp.read()
    _, _, usage = os.wait4(pid, 0)
    cpu_s = usage.ru_utime + usage.ru_stime
    if not payload:
        raise OutOfCpuTime(f"no result within {CPU_LIMIT_S} s of CPU time")
    kind, value = pickle.loads(payload)
    if kind == "opensim":
        raise RuntimeError(value)
    if kind == "fixture":
        raise FixtureError(value)
    return value, cpu_s


def run_with_retry(osim, start: StartState, schedule, sample_dt):
    """``simulate`` at the first accuracy OpenSim accepts; returns (result, accuracy, attempts).

    Raises OutOfCpuTime as soon as one accuracy runs out of CPU time (a looser one chatters too).
    """
    attempts = []
    for accuracy in ACCURACIES:
        try:
            result, cpu_s = run_in_child(
                lambda: simulate(osim, start, schedule, accuracy, sample_dt)
            )
        except RuntimeError as err:
            attempts.append({"accuracy": accuracy, "result": f"failed: {err}"})
            continue
        attempts.append({"accuracy": accuracy, "result": "ok", "cpu_time_s": cpu_s})
        return result, accuracy, attempts
    raise FixtureError(f"{start.case}: OpenSim failed at every accuracy: {attempts}")


def describe(osim, start: StartState) -> str:
    """Contact and prosthesis situation of the start state, one line without commas."""
    sim, _, _ = fwd.build(osim, "contact")
    spheres = contact_spheres(osim, sim.model)
    apply_state(sim, start.values, start.speeds, f"case {start.case}")
    sim.model.realizeDynamics(sim.state)
    kin = sphere_kinematics(spheres, sim.state)
    grf_r = fwd.grf_on_foot(osim, sim.model, sim.state, "foot_r")
    grf_l = fwd.grf_on_foot(osim, sim.model, sim.state, "foot_l")
    parts = [start.criterion + (f" (score {start.score:.3g})" if start.score is not None else "")]
    for foot, grf in (("r", grf_r), ("l", grf_l)):
        heel, toes = FEET[foot]
        d = " ".join(
            f"{n.split('_')[1]} {1000 * kin[n][0]:.1f}mm/{kin[n][2]:+.2f}m/s" for n in (heel, *toes)
        )
        parts.append(f"{foot}: {d} Fy {grf[1]:.0f}N")
    parts.append(
        f"knee_l {math.degrees(start.values['knee_angle_l']):.1f}deg/"
        f"{start.speeds['knee_angle_l']:+.2f}rad/s ankle_l "
        f"{math.degrees(start.values['ankle_angle_l']):.1f}deg/"
        f"{start.speeds['ankle_angle_l']:+.2f}rad/s"
    )
    text = "; ".join(parts)
    if "," in text:
        raise FixtureError(f"internal error: description of {start.case} contains a comma")
    return text


INDEX_HEADER = [
    "case",
    "source",
    "frame",
    "policy_seed",
    "episode",
    "step",
    "excitation_seed",
    "excitation",
    "accuracy",
    "description",
] + [f"{p}_{f}_{a}" for p in ("impulse", "impulse10") for f in "rl" for a in "xyz"] + ["m_g_T"]


def opt(value) -> str:
    """Empty field for None."""
    return "" if value is None else str(value)


def run_cases(osim, only: list[str] | None = None) -> None:
    """Write the whole family into ``CASES_DIR``."""
    import numpy as np  # noqa: PLC0415  (only this sub-command needs NumPy)

    probe, _, _ = fwd.build(osim, "contact")
    data = load_imitation_data(REPO_ROOT / DATA_PATH, probe.coords)
    starts = imitation_start_states(osim, probe, data) + read_policy_states(probe.coords)
    names = [s.case for s in starts]
    if len(set(names)) != len(names):
        raise FixtureError(f"duplicate case names in {names}")
    unknown = [n for n in only or [] if n not in names]
    if unknown:
        expected = ", ".join(names)
        raise FixtureError(f"cases: unknown case {unknown[0]!r}, expected one of {expected}")
    muscles, others = fwd.actuator_names(probe)
    out_dir = REPO_ROOT / CASES_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    index_rows, per_case_meta, dropped = [], {}, {}
    gravity = abs(probe.model.getGravity().get(1))
    for i, start in enumerate(starts):
        if only and start.case not in only:
            continue
        kind = "iid" if i % 2 == 0 else "smooth"
        replaced = []
        for retry in range(MAX_SEED_RETRIES + 1):
            seed = SEED_BASE + i + SEED_RETRY_STRIDE * retry
            schedule = excitations(np.random.default_rng(seed), kind, len(muscles), len(others))
            try:
                (header, rows, _, wall, mass), accuracy, attempts = run_with_retry(
                    osim, start, schedule, None
                )
                (_, _, samples, fine_wall, _), fine_accuracy, fine_attempts = run_with_retry(
                    osim, start, schedule, FINE_DT_S
                )
                break
            except OutOfCpuTime as err:
                replaced.append({"excitation_seed": seed, "reason": str(err)})
                print(f"{start.case}: seed {seed}: {err}; next seed", flush=True)
        else:
            dropped[start.case] = replaced
            for stale in (out_dir / f"{start.case}.csv", out_dir / f"{start.case}_controls.csv"):
                stale.unlink(missing_ok=True)
            print(f"{start.case}: dropped (every excitation seed ran out of CPU time)", flush=True)
            continue
        coarse = [
            (float(r[0]), [float(x) for x in r[-6:-3]], [float(x) for x in r[-3:]]) for r in rows
        ]
        fine_at_steps = samples[:: round(fwd.CONTROL_STEP_S / FINE_DT_S)]
        if [s[0] for s in fine_at_steps] != [c[0] for c in coarse]:
            raise FixtureError(f"{start.case}: internal error, impulse-run step times differ")
        grf_gap = max(
            abs(a - b)
            for c, f in zip(coarse, fine_at_steps)
            for a, b in zip(c[1] + c[2], f[1] + f[2])
        )
        write_csv(out_dir / f"{start.case}.csv", header, rows)
        write_csv(
            out_dir / f"{start.case}_controls.csv",
            ["time"] + muscles + others,
            [[fmt(step_time(k))] + [fmt(u) for u in schedule[k]] for k in range(fwd.NUM_STEPS)],
        )
        mgt = mass * gravity * fwd.NUM_STEPS * fwd.CONTROL_STEP_S
        index_rows.append(
            [
                start.case,
                start.source,
                opt(start.frame),
                opt(start.policy_seed),
                opt(start.episode),
                opt(start.step),
                str(seed),
                kind,
                fmt(accuracy),
                describe(osim, start),
            ]
            + [fmt(x) for x in impulses(samples)]
            + [fmt(x) for x in impulses(coarse)]
            + [fmt(mgt)]
        )
        per_case_meta[start.case] = {
            "replaced_excitation_seeds": replaced,
            "attempts": attempts,
            "impulse_run_attempts": fine_attempts,
            "impulse_run_accuracy": fine_accuracy,
            "max_grf_difference_at_step_boundaries_N": grf_gap,
            "wall_time_s": wall,
            "impulse_run_wall_time_s": fine_wall,
        }
        print(
            f"{start.case}: accuracy {accuracy}, {wall:.1f} s; impulse run {fine_wall:.1f} s, "
            f"GRF gap {grf_gap:.3g} N",
            flush=True,
        )
    order = {s.case: i for i, s in enumerate(starts)}
    if only:
        # A partial re-run updates its cases in an existing index and leaves the others.
        index_path, meta_path = out_dir / "cases.csv", out_dir / "cases.meta.json"
        if not index_path.is_file() or not meta_path.is_file():
            print(f"{CASES_DIR}/cases.csv not written (partial run without an existing index)")
            return
        with index_path.open(newline="") as handle:
            old_rows = list(csv.reader(handle))
        if not old_rows or old_rows[0] != INDEX_HEADER:
            raise FixtureError(f"{index_path}:1: header differs from the expected index header")
        old_meta = json.loads(meta_path.read_text())
        kept = [r for r in old_rows[1:] if r[0] not in only]
        index_rows = sorted(kept + index_rows, key=lambda r: order.get(r[0], len(order)))
        per_case_meta = {
            **{k: v for k, v in old_meta.get("cases", {}).items() if k not in only},
            **per_case_meta,
        }
        dropped = {
            **{k: v for k, v in old_meta.get("dropped_cases", {}).items() if k not in only},
            **dropped,
        }
    per_case_meta = dict(sorted(per_case_meta.items(), key=lambda kv: order.get(kv[0], 0)))
    write_csv(out_dir / "cases.csv", INDEX_HEADER, index_rows)
    write_json(out_dir / "cases.meta.json", cases_meta(osim, np, per_case_meta, dropped))


def cases_meta(osim, np, per_case: dict, dropped: dict) -> dict:
    """``cases.meta.json``."""
    meta = fwd.common_meta(osim)
    for key in ("start_row", "start_row_definition"):
        meta.pop(key)
    return {
        **meta,
        "script": f"{fwd.SCRIPT_NAME} cases",
        "policy_states_file": POLICY_STATES_FILE,
        "policy_states_sha256": fwd.sha256_of(REPO_ROOT / POLICY_STATES_FILE),
        "numpy_version": np.__version__,
        "integrator": "RungeKuttaMerson (Manager.IntegratorMethod_RungeKuttaMerson; all other "
        "integrator settings OpenSim defaults)",
        "accuracies_tried": list(ACCURACIES),
        "control_semantics": "as contact.csv: PrescribedController with one Constant per "
        "actuator; before step k the constants are set to <case>_controls.csv row k, then one "
        "Manager (created once after the start state) integrates to t = (k+1)/100; rows at "
        "t = 0, 0.01, ..., 0.30",
        "start_state": "every case starts at t = 0 from row 0 of <case>.csv: all 17 coordinates "
        "and speeds set (setValue enforceConstraints=false; locked coordinates must hold their "
        "locked values), then Model.equilibrateMuscles; muscle activations at Thelen "
        "default_activation, actuator activations at default_activation (a policy episode's "
        "muscle states are not carried over). Imitation cases: data/175-FIX.csv frame 'frame'. "
        "Policy cases: policy_start_states.csv",
        "imitation_events": "Zeni et al. 2008 (Gait & Posture 27:710-714): heel strike = maximum "
        "of heel-sphere x minus pelvis x, toe-off = minimum of mean toe-sphere x minus pelvis x "
        f"(extremum of a +-{EVENT_WINDOW}-frame window); mid_stance = 50 %, push_off = 85 % of "
        "heel strike -> toe-off; mid_swing = 50 % of toe-off -> next heel strike. Cycles used: "
        f"{IMITATION_CYCLES}",
        "excitations": "seed = excitation_seed, numpy.random.default_rng(seed); kind alternates "
        "iid / smooth by case index. iid: muscles U[0.01, 1], actuators U[-1, 1] per step "
        "(drawn as a 30x15 then a 30x2 array). smooth: per control (model order) offset, 3 "
        "amplitudes, then all frequencies, then all phases: muscles offset U[0.1, 0.6], "
        "amplitudes U[0, 0.25]; actuators offset U[-0.3, 0.3], amplitudes U[0, 0.4]; "
        "frequencies U[0.5, 5] Hz; phases U[0, 2 pi); u_k = clip(offset + sum a sin(2 pi f t_k "
        "+ p)) with t_k = k/100, muscles to [0.01, 1], actuators to [-1, 1]",
        "columns": "<case>.csv: exactly those of contact.csv (see contact.meta.json); "
        "<case>_controls.csv: those of controls.csv",
        "index_columns": {
            "frame": "imitation cases: 0-based data row of data/175-FIX.csv (empty for policy)",
            "policy_seed/episode/step": "policy cases: tfa record --seed, 0-based episode, "
            "0-based step (empty for imitation)",
            "accuracy": "integrator accuracy of <case>.csv (first of accuracies_tried that "
            "OpenSim accepted)",
            "description": "criterion; per foot the heel/toe1/toe2 sphere penetration (mm, > 0 "
            "= penetrating) and lowest-point vertical speed, the foot's GRF Fy at the start "
            "state (before equilibration of the muscles, which does not change it); prosthetic "
            "knee and ankle angle and speed",
            "impulse_<foot>_<axis>": "integral over [0, 0.3] s of the GRF on that foot (N s, "
            "ground frame: x fore-aft, y vertical, z lateral), trapezoid over a separate run of "
            f"the same case whose Manager also stops every {FINE_DT_S} s (600 intervals); "
            "stopping only perturbs the solution within the integrator accuracy "
            "(max_grf_difference_at_step_boundaries_N per case below)",
            "impulse10_<foot>_<axis>": "the same integral by the trapezoid over the 31 rows of "
            "<case>.csv (what a test sampling only at step boundaries sees)",
            "m_g_T": "total mass * |gravity| * 0.3 s (N s), the scale of the 5 % impulse test",
        },
        "excitation_seed_retries": f"a run that exceeds {CPU_LIMIT_S} s of CPU time "
        "(RungeKuttaMerson crawling through the on/off chattering of a foot force under "
        "Simbody's early return in HuntCrossleyForceImpl::calcForce; looser accuracies crawl "
        "too) is abandoned and the case "
        f"re-drawn with excitation_seed + {SEED_RETRY_STRIDE}; per case "
        "'replaced_excitation_seeds' lists the abandoned seeds; a case whose "
        f"{MAX_SEED_RETRIES + 1} draws all run out is dropped and listed in dropped_cases",
        "wall_time_s_definition": "wall-clock time of the 30 integrate() calls of <case>.csv "
        "(s). It, impulse_run_wall_time_s and the attempts' cpu_time_s (CPU time of the whole "
        "run's process: model build, equilibration, integration) are the only "
        "non-reproducible fields",
        "dropped_cases": dropped,
        "cases": per_case,
    }


def select_main(osim, args: list[str]) -> None:
    """``select-policy-states --policy DIR SEED=file.mot ...``: write the policy start states."""
    usage = (
        "select-policy-states: expected --policy <run folder> then one or more tfa record --mot "
        "files as SEED=path (e.g. --policy /tmp/c1 1=/tmp/ep1.mot)"
    )
    if len(args) < 3 or args[0] != "--policy":
        raise FixtureError(usage)
    run_dir = Path(args[1])
    checkpoint = run_dir / "checkpoint.bin"
    if not checkpoint.is_file():
        raise FixtureError(f"{checkpoint}: file not found (expected a trained tfa run folder)")
    metrics = run_dir / "metrics.csv"
    iterations = (
        max(0, len(metrics.read_text().strip().split("\n")) - 1) if metrics.is_file() else None
    )
    mot_paths = []
    for arg in args[2:]:
        seed_text, sep, path = arg.partition("=")
        if not sep or not seed_text.isdigit():
            raise FixtureError(f"select-policy-states: '{arg}': expected SEED=path.mot")
        mot_paths.append((int(seed_text), Path(path)))
    probe, _, _ = fwd.build(osim, "contact")
    candidates = policy_candidates(osim, probe, mot_paths)
    starts = select_policy_states(candidates)
    sources = [{"policy_seed": s, "file": p.name, "sha256": fwd.sha256_of(p)} for s, p in mot_paths]
    policy = {
        "run": run_dir.name,
        "checkpoint_sha256": fwd.sha256_of(checkpoint),
        "iterations_in_metrics_csv": iterations,
    }
    write_policy_states(probe, starts, sources, policy)
    for s in starts:
        print(f"{s.case}: score {s.score:.3g}")
