#!/usr/bin/env python3
"""OpenSim 4.6 Static Optimization and Inverse Dynamics reference fixtures (thesis model).

Run from anywhere (paths are resolved against the repository root):

    python3 tools/opensim_static_opt.py                       # ~5 min: the committed fixture
    python3 tools/opensim_static_opt.py --reserve-optimal-force 1   # with reserves (66 min)

What it does, exactly (mirrored by ``musculo::static_opt``):

* Model ``models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim`` with six **pelvis residual
  actuators** appended: one ``CoordinateActuator`` per pelvis coordinate (``pelvis_tilt`` ...
  ``pelvis_tz``), named ``residual_<coordinate>``, ``optimal_force`` = ``RESIDUAL_OPTIMAL_FORCE``,
  controls unbounded (OpenSim's default ``min_control = -inf``, ``max_control = +inf``).
  With ``--reserve-optimal-force F`` > 0 also one **reserve actuator** per other unlocked
  coordinate (``reserve_<coordinate>``, ``optimal_force`` = F, unbounded). The committed fixture
  has **no reserves** (F = 0): the thesis model is too weak for this gait in about a quarter of
  the frames (muscles at activation 1 and still short of the hip / ankle torques); OpenSim's
  IPOPT fails there (its output for those frames is its last iterate) and tfa with
  ``reserve_optimal_force = 0`` reports them infeasible, so the tests compare the frames tfa
  solves. With reserves (``--reserve-optimal-force 1``, tfa's default) OpenSim 4.6 needs 66 min
  (IPOPT's limited-memory Hessian converges slowly on the reserve-dominated frames); that fixture
  goes to ``tests/fixtures/static_opt/reserves_<F>/`` and is compared over every frame.
  Nothing else is added: the model's HuntCrossleyForces and CoordinateLimitForces stay in the
  force set and are evaluated on the prescribed kinematics, as AnalyzeTool always does.
* Motion: every coordinate column of ``data/175-FIX.csv`` (radians / metres) written as a
  ``.mot`` (``inDegrees=no``); OpenSim differentiates it itself (GCV quintic splines, no
  low-pass filter: ``lowpass_cutoff_frequency_for_coordinates = -1``).
* AnalyzeTool + StaticOptimization: ``activation_exponent = 2``, ``use_muscle_physiology =
  true``, ``optimizer_convergence_criterion = CONVERGENCE``, ``optimizer_max_iterations =
  MAX_ITERATIONS``, over every frame of the data.
* InverseDynamicsTool on the same motion and model (muscles excluded, every other force kept,
  no filter): generalized forces per unlocked coordinate.

Writes into ``tests/fixtures/static_opt/``:

* ``activations.csv``      time, one column per actuator (15 muscles, knee_actuator,
                           ankle_actuator, the six residuals[, the eight reserves]) — OpenSim's
                           ``_activation.sto`` (8 significant digits, as OpenSim prints them)
* ``inverse_dynamics.csv`` time, one ``<coordinate>`` column per unlocked coordinate (N·m or N)
* ``activations.meta.json`` provenance (version, sha256 of model and data, settings)
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from opensim_reference import (  # noqa: E402
    DATA_PATH,
    REPO_ROOT,
    FixtureError,
    coordinate_names,
    fmt,
    import_opensim,
    load_imitation_data,
    read_storage,
    sha256_of,
    write_csv,
    write_json,
)

MODEL_FILE = "models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim"
OUT_DIR = "tests/fixtures/static_opt"
SCRIPT_NAME = "tools/opensim_static_opt.py"
RESIDUAL_OPTIMAL_FORCE = 1000.0
"""Optimal force of each pelvis residual actuator (N or N·m); same default in tfa."""
PELVIS = ["pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz"]
CONVERGENCE = 1e-8
MAX_ITERATIONS = 1000


def main() -> int:
    reserve_optimal_force = 0.0
    args = sys.argv[1:]
    if args:
        if len(args) != 2 or args[0] != "--reserve-optimal-force":
            raise FixtureError("usage: opensim_static_opt.py [--reserve-optimal-force F]")
        try:
            reserve_optimal_force = float(args[1])
        except ValueError:
            raise FixtureError(f"--reserve-optimal-force '{args[1]}': expected a number") from None
    osim = import_opensim()
    model_path = REPO_ROOT / MODEL_FILE
    model = osim.Model(str(model_path))
    model.initSystem()
    coords = coordinate_names(model)
    data = load_imitation_data(REPO_ROOT / DATA_PATH, coords)
    for name in PELVIS:
        act = osim.CoordinateActuator(name)
        act.setName(f"residual_{name}")
        act.setOptimalForce(RESIDUAL_OPTIMAL_FORCE)
        model.addForce(act)
    cs = model.getCoordinateSet()
    unlocked = [cs.get(i).getName() for i in range(cs.getSize()) if not cs.get(i).get_locked()]
    for name in unlocked:
        if name in PELVIS or reserve_optimal_force <= 0.0:
            continue
        act = osim.CoordinateActuator(name)
        act.setName(f"reserve_{name}")
        act.setOptimalForce(reserve_optimal_force)
        model.addForce(act)
    model.finalizeConnections()

    out_dir = REPO_ROOT / OUT_DIR
    if reserve_optimal_force > 0.0:
        out_dir = out_dir / f"reserves_{reserve_optimal_force:g}"
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        mot = tmp / "motion.mot"
        n = data.num_frames
        header = f"motion\nversion=1\nnRows={n}\nnColumns={len(coords) + 1}\ninDegrees=no\nendheader\n"
        body = "time\t" + "\t".join(coords) + "\n"
        for r in range(n):
            body += "\t".join([fmt(data.times[r])] + [fmt(data.values[c][r]) for c in coords]) + "\n"
        mot.write_text(header + body)
        model_file = tmp / "model.osim"
        model.printToXML(str(model_file))

        tool = osim.AnalyzeTool()
        tool.setName("so")
        tool.setModelFilename(str(model_file))
        tool.setCoordinatesFileName(str(mot))
        tool.setLowpassCutoffFrequency(-1)
        tool.setInitialTime(data.times[0])
        tool.setFinalTime(data.times[-1])
        tool.setResultsDir(str(tmp))
        so = osim.StaticOptimization()
        so.setStartTime(data.times[0])
        so.setEndTime(data.times[-1])
        so.setActivationExponent(2.0)
        so.setUseMusclePhysiology(True)
        so.setConvergenceCriterion(CONVERGENCE)
        so.setMaxIterations(MAX_ITERATIONS)
        tool.getAnalysisSet().cloneAndAppend(so)
        setup = tmp / "so_setup.xml"
        tool.printToXML(str(setup))
        tool = osim.AnalyzeTool(str(setup))
        tool.run()
        so = read_storage(tmp / "so_StaticOptimization_activation.sto")
        labels, rows = so.labels, so.rows

        idt = osim.InverseDynamicsTool()
        idt.setName("id")
        idt.setModelFileName(str(model_file))
        idt.setCoordinatesFileName(str(mot))
        idt.setLowpassCutoffFrequency(-1)
        idt.setStartTime(data.times[0])
        idt.setEndTime(data.times[-1])
        excluded = osim.ArrayStr()
        excluded.append("Muscles")
        idt.setExcludedForces(excluded)
        idt.setResultsDir(str(tmp))
        idt.setOutputGenForceFileName("id.sto")
        id_setup = tmp / "id_setup.xml"
        idt.printToXML(str(id_setup))
        osim.InverseDynamicsTool(str(id_setup)).run()
        inverse = read_storage(tmp / "id.sto")
        id_labels, id_rows = inverse.labels, inverse.rows
    wall = time.time() - t0

    if len(rows) != data.num_frames:
        raise FixtureError(f"OpenSim SO wrote {len(rows)} rows, expected {data.num_frames}")
    write_csv(out_dir / "activations.csv", labels, [[fmt(v) for v in r] for r in rows])
    # ID labels are '<coordinate>_moment' / '<coordinate>_force'.
    id_cols = []
    for c in unlocked:
        for suffix in ("_moment", "_force"):
            if c + suffix in id_labels:
                id_cols.append(id_labels.index(c + suffix))
                break
        else:
            raise FixtureError(f"OpenSim ID output has no column for '{c}'")
    write_csv(
        out_dir / "inverse_dynamics.csv",
        ["time"] + unlocked,
        [[fmt(r[0])] + [fmt(r[i]) for i in id_cols] for r in id_rows],
    )
    write_json(
        out_dir / "activations.meta.json",
        {
            "script": SCRIPT_NAME,
            "opensim_version": osim.GetVersion(),
            "model": MODEL_FILE,
            "model_sha256": sha256_of(model_path),
            "data": str(DATA_PATH),
            "data_sha256": sha256_of(REPO_ROOT / DATA_PATH),
            "residual_actuators": [f"residual_{p}" for p in PELVIS],
            "residual_optimal_force": RESIDUAL_OPTIMAL_FORCE,
            "reserve_actuators": [
                f"reserve_{c}" for c in unlocked if c not in PELVIS and reserve_optimal_force > 0
            ],
            "reserve_optimal_force": reserve_optimal_force,
            "activation_exponent": 2.0,
            "use_muscle_physiology": True,
            "optimizer_convergence_criterion": CONVERGENCE,
            "optimizer_max_iterations": MAX_ITERATIONS,
            "lowpass_cutoff_frequency_for_coordinates": -1,
            "frames": data.num_frames,
            "wall_time_s": round(wall, 1),
        },
    )
    print(f"wrote {out_dir} ({data.num_frames} frames, {wall:.1f} s)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except FixtureError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(1)
