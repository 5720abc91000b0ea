#!/usr/bin/env python3
"""OpenSim 4.6 kinematic reference fixtures for the Rust re-implementation.

Run from anywhere (paths are resolved against the repository root):

    python3 tools/opensim_reference.py

For each reference model and for imitation-data frames 0, 20, ..., 1040 of
``data/175-FIX.csv`` this script sets every coordinate value and speed from the
data, realises the OpenSim state to ``Stage::Velocity`` and writes, into
``tests/fixtures/kinematics/``:

* ``<model>_body_poses.csv``      body origin in ground (m) and rotation ground<-body
* ``<model>_muscle_geometry.csv`` GeometryPath length, lengthening speed, moment arms
* ``<model>_path_points.csv``     ground positions of the currently active path points
* ``<model>_coordinates.csv``     coordinate values/speeds actually in the state
* ``<csv stem>.meta.json``        provenance of each CSV (OpenSim version, sha256, choices)

Every CSV is plain (header row, no comments), floats are written with
``repr`` (shortest string that round-trips to the same IEEE-754 double), and a
re-run regenerates every file byte-identically.

Bad input (missing file, missing column, unparsable number) terminates with a
one-line error naming the file, line/column and what was expected.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
"""Repository root (parent of ``tools/``)."""

DATA_PATH = "data/175-FIX.csv"
"""Imitation data, relative to the repository root."""

MODELS = (
    ("tfa_amputee", "models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim"),
    ("gait14dof22musc", "models/osim/OS4_gait14dof22musc.osim"),
)
"""(fixture name, model path relative to the repository root)."""

FRAMES = tuple(range(0, 1041, 20))
"""0-based data rows sampled for the kinematic fixtures (53 frames)."""

PATH_POINT_FRAMES = (0, 20, 40)
"""0-based data rows for which the active path points are written."""

OUT_DIR = "tests/fixtures/kinematics"
"""Output directory, relative to the repository root."""

SCRIPT_NAME = "tools/opensim_reference.py"


class FixtureError(Exception):
    """Bad input or an OpenSim result we refuse to write; message is one line."""


def fmt(value: float) -> str:
    """Format a float with full round-trip precision; refuse non-finite values."""
    value = float(value)
    if not math.isfinite(value):
        raise FixtureError(f"refusing to write non-finite value {value!r}")
    return repr(value)


def sha256_of(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass
class ImitationData:
    """Coordinate values and speeds of ``data/175-FIX.csv`` (rad, m, rad/s, m/s)."""

    path: Path
    times: list[float]
    values: dict[str, list[float]]
    speeds: dict[str, list[float]]

    @property
    def num_frames(self) -> int:
        """Number of data rows."""
        return len(self.times)


def load_imitation_data(path: Path, coordinates: list[str]) -> ImitationData:
    """Read ``time`` and ``<coord>``/``<coord>_speed`` for every coordinate.

    The first column is an unnamed pandas index and is ignored; other columns
    not needed are ignored too.
    """
    if not path.is_file():
        raise FixtureError(f"{path}: file not found (expected the osim-rl imitation CSV)")
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise FixtureError(f"{path}:1: empty file, expected a header row")
    header = rows[0]
    wanted = ["time"] + [n for c in coordinates for n in (c, f"{c}_speed")]
    index = {}
    for name in wanted:
        if name not in header:
            raise FixtureError(f"{path}:1: missing column '{name}'")
        index[name] = header.index(name)
    columns: dict[str, list[float]] = {name: [] for name in wanted}
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise FixtureError(
                f"{path}:{line_no}: {len(row)} fields, expected {len(header)} like the header"
            )
        for name in wanted:
            text = row[index[name]]
            try:
                number = float(text)
            except ValueError:
                raise FixtureError(
                    f"{path}:{line_no}: column '{name}' = '{text}', expected a number"
                ) from None
            if not math.isfinite(number):
                raise FixtureError(
                    f"{path}:{line_no}: column '{name}' = '{text}', expected a finite number"
                )
            columns[name].append(number)
    return ImitationData(
        path=path,
        times=columns["time"],
        values={c: columns[c] for c in coordinates},
        speeds={c: columns[f"{c}_speed"] for c in coordinates},
    )


def import_opensim():
    """Import ``opensim`` with a one-line error if it is missing; silence info logs."""
    try:
        import opensim as osim  # noqa: PLC0415
    except ImportError:
        raise FixtureError(
            "python module 'opensim' not found: pip install opensim==4.6 (python 3.11)"
        ) from None
    osim.Logger.setLevelString("error")
    return osim


def load_model(osim, path: Path):
    """Load an ``.osim`` model and build its system; returns (model, default state)."""
    if not path.is_file():
        raise FixtureError(f"{path}: model file not found")
    try:
        model = osim.Model(str(path))
        state = model.initSystem()
    except RuntimeError as err:
        first = (str(err).strip().splitlines() or ["?"])[0]
        raise FixtureError(f"{path}: OpenSim could not load the model: {first}") from None
    return model, state


def coordinate_names(model) -> list[str]:
    """Coordinate names in model (CoordinateSet) order."""
    cs = model.getCoordinateSet()
    return [cs.get(i).getName() for i in range(cs.getSize())]


def is_root_coordinate(coordinate) -> bool:
    """True for the coordinates of the joint attached to ground (the pelvis joint)."""
    parent = coordinate.getJoint().getParentFrame().findBaseFrame()
    return parent.getName() == "ground"


@dataclass
class LockedCoordinateReport:
    """What happened to one locked coordinate when the data was applied."""

    name: str
    locked_default: float
    data_values_equal_default: bool
    unlocked_to_set: bool

    def to_json(self) -> dict:
        """JSON-serialisable dict."""
        return {
            "coordinate": self.name,
            "locked_default_value": self.locked_default,
            "data_values_equal_locked_default": self.data_values_equal_default,
            "unlocked_to_set": self.unlocked_to_set,
        }


def locked_coordinate_reports(model, data: ImitationData, rows) -> list[LockedCoordinateReport]:
    """Compare the data's value of every locked coordinate with its locked default."""
    reports = []
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        coord = cs.get(i)
        if not coord.get_locked():
            continue
        default = coord.getDefaultValue()
        equal = all(data.values[coord.getName()][r] == default for r in rows)
        reports.append(
            LockedCoordinateReport(
                name=coord.getName(),
                locked_default=default,
                data_values_equal_default=equal,
                unlocked_to_set=not equal,
            )
        )
    return reports


def apply_frame(model, state, data: ImitationData, row: int) -> None:
    """Set time, every coordinate value and speed of data row ``row``; realise velocity.

    Values are set without assembly (``enforceConstraints=False``) so the state
    holds exactly the data's q. OpenSim ignores ``setValue`` on a locked
    coordinate whose value differs from the current one; in that case the
    coordinate is unlocked, set, and locked again at the new value.
    """
    state.setTime(data.times[row])
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        coord = cs.get(i)
        name = coord.getName()
        value = data.values[name][row]
        if coord.getLocked(state) and coord.getValue(state) != value:
            coord.setLocked(state, False)
            coord.setValue(state, value, False)
            coord.setLocked(state, True)
        else:
            coord.setValue(state, value, False)
        coord.setSpeedValue(state, data.speeds[name][row])
    model.realizeVelocity(state)
    for i in range(cs.getSize()):
        coord = cs.get(i)
        name = coord.getName()
        if coord.getValue(state) != data.values[name][row]:
            raise FixtureError(
                f"{data.path}:{row + 2}: coordinate '{name}' is {coord.getValue(state)!r} in the "
                f"OpenSim state after setting {data.values[name][row]!r} (clamped/locked?)"
            )


@dataclass
class StorageTable:
    """An OpenSim storage file (``.mot``/``.sto``): header lines, column labels, numeric rows."""

    header: list[str]
    labels: list[str]
    labels_line: int
    """1-based line number of the labels (for messages)."""
    rows: list[list[float]]


def read_storage(path: Path) -> StorageTable:
    """Read an OpenSim ``.mot``/``.sto`` (header up to ``endheader``, tab-separated labels, one row of
    numbers per line). Raises FixtureError naming the file and line on a missing file, a missing
    ``endheader``, a row of the wrong width or a field that is not a number."""
    if not path.is_file():
        raise FixtureError(f"{path}: file not found (expected an OpenSim .mot/.sto file)")
    lines = path.read_text().splitlines()
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise FixtureError(f"{path}: no 'endheader' line (expected an OpenSim .mot/.sto file)") from None
    if end + 1 >= len(lines):
        raise FixtureError(f"{path}:{end + 2}: no column labels after 'endheader'")
    labels = [label.strip() for label in lines[end + 1].split("\t")]
    rows = []
    for line_no, line in enumerate(lines[end + 2 :], start=end + 3):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != len(labels):
            raise FixtureError(f"{path}:{line_no}: {len(fields)} values, expected {len(labels)}")
        try:
            rows.append([float(x) for x in fields])
        except ValueError:
            raise FixtureError(f"{path}:{line_no}: a field is not a number") from None
    return StorageTable(header=lines[:end], labels=labels, labels_line=end + 2, rows=rows)


def write_csv(path: Path, header: list[str], rows: list[list[str]]) -> None:
    """Write a plain CSV with ``\\n`` line endings."""
    for row in rows:
        if len(row) != len(header):
            raise FixtureError(f"{path}: internal error, row width {len(row)} != {len(header)}")
    text = ",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows)
    path.write_text(text)


def write_json(path: Path, obj: dict) -> None:
    """Write pretty JSON with a trailing newline."""
    path.write_text(json.dumps(obj, indent=2) + "\n")


def generate_model_fixtures(osim, fixture: str, model_rel: str, out_dir: Path) -> dict:
    """Write all kinematic fixtures of one model; return {csv stem: metadata dict}."""
    model_path = REPO_ROOT / model_rel
    model, state = load_model(osim, model_path)
    coords = coordinate_names(model)
    data = load_imitation_data(REPO_ROOT / DATA_PATH, coords)
    for row in FRAMES:
        if row >= data.num_frames:
            raise FixtureError(
                f"{data.path}: frame {row} requested but the file has {data.num_frames} data rows"
            )
    cs = model.getCoordinateSet()
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    ma_coords = [
        cs.get(i)
        for i in range(cs.getSize())
        if not cs.get(i).get_locked() and not is_root_coordinate(cs.get(i))
    ]
    locked = locked_coordinate_reports(model, data, FRAMES)

    pose_header = ["frame", "time"]
    for body in bodies:
        b = body.getName()
        pose_header += [f"{b}_x", f"{b}_y", f"{b}_z"]
        pose_header += [f"{b}_r{i}{j}" for i in range(3) for j in range(3)]
    geom_header = ["frame", "time"]
    for mus in muscles:
        m = mus.getName()
        geom_header += [f"{m}_mtu_length", f"{m}_lengthening_speed"]
        geom_header += [f"{m}_moment_arm_{c.getName()}" for c in ma_coords]
    coord_header = ["frame", "time"] + [n for c in coords for n in (c, f"{c}_speed")]
    pp_header = ["frame", "muscle", "point_index", "name", "body", "x", "y", "z"]

    pose_rows, geom_rows, coord_rows, pp_rows = [], [], [], []
    for row in FRAMES:
        apply_frame(model, state, data, row)
        prefix = [str(row), fmt(data.times[row])]

        pose = list(prefix)
        for body in bodies:
            xform = body.getTransformInGround(state)
            p = xform.p()
            rot = xform.R()
            pose += [fmt(p.get(k)) for k in range(3)]
            pose += [fmt(rot.get(i, j)) for i in range(3) for j in range(3)]
        pose_rows.append(pose)

        geom = list(prefix)
        for mus in muscles:
            path = mus.getGeometryPath()
            geom += [fmt(path.getLength(state)), fmt(path.getLengtheningSpeed(state))]
            geom += [fmt(mus.computeMomentArm(state, c)) for c in ma_coords]
        geom_rows.append(geom)

        coord_row = list(prefix)
        for name in coords:
            coord = cs.get(name)
            coord_row += [fmt(coord.getValue(state)), fmt(coord.getSpeedValue(state))]
        coord_rows.append(coord_row)

        if row in PATH_POINT_FRAMES:
            for mus in muscles:
                current = mus.getGeometryPath().getCurrentPath(state)
                for k in range(current.getSize()):
                    point = current.get(k)
                    loc = point.getLocationInGround(state)
                    pp_rows.append(
                        [
                            str(row),
                            mus.getName(),
                            str(k),
                            point.getName(),
                            point.getParentFrame().getName(),
                            fmt(loc.get(0)),
                            fmt(loc.get(1)),
                            fmt(loc.get(2)),
                        ]
                    )

    write_csv(out_dir / f"{fixture}_body_poses.csv", pose_header, pose_rows)
    write_csv(out_dir / f"{fixture}_muscle_geometry.csv", geom_header, geom_rows)
    write_csv(out_dir / f"{fixture}_path_points.csv", pp_header, pp_rows)
    write_csv(out_dir / f"{fixture}_coordinates.csv", coord_header, coord_rows)

    common = {
        "fixture": fixture,
        "script": SCRIPT_NAME,
        "opensim_version": osim.GetVersion(),
        "opensim_version_and_date": osim.GetVersionAndDate(),
        "model_file": model_rel,
        "model_sha256": sha256_of(model_path),
        "data_file": DATA_PATH,
        "data_sha256": sha256_of(data.path),
        "integrator": None,
        "accuracy": None,
        "frame_definition": "0-based data row of data/175-FIX.csv (its unnamed index column "
        "is frame + 49); time is the data's time column (s)",
        "procedure": "model.initSystem(); per frame: state.setTime(time); for every coordinate "
        "Coordinate.setValue(state, q, enforceConstraints=False) and setSpeedValue(state, u) from "
        "the data; model.realizeVelocity(state). No assembly, no clamping (no coordinate is "
        "clamped).",
        "locked_coordinates": [r.to_json() for r in locked],
        "spatial_transform_convention": "checked numerically: CustomJoint rotations are body-fixed, "
        "R_parent_child = R(axis1, q1) R(axis2, q2) R(axis3, q3); translations are along "
        "parent-frame axes",
        "bodies": [b.getName() for b in bodies],
        "muscles": [m.getName() for m in muscles],
        "coordinates": coords,
    }
    return {
        f"{fixture}_body_poses": {
            **common,
            "frames": list(FRAMES),
            "columns": "frame,time, then per body (BodySet order) <body>_x,<body>_y,<body>_z,"
            "<body>_r00..<body>_r22",
            "convention": "<body>_x,_y,_z = body origin in ground (m); <body>_rIJ = element (I,J) "
            "of the rotation matrix R_GB (ground <- body, v_ground = R_GB v_body), row-major; "
            "from Body.getTransformInGround(state)",
        },
        f"{fixture}_muscle_geometry": {
            **common,
            "frames": list(FRAMES),
            "moment_arm_coordinates": [c.getName() for c in ma_coords],
            "columns": "frame,time, then per muscle (file order) <muscle>_mtu_length,"
            "<muscle>_lengthening_speed,<muscle>_moment_arm_<coord> for each moment-arm coordinate",
            "convention": "<muscle>_mtu_length = GeometryPath.getLength (m); "
            "<muscle>_lengthening_speed = GeometryPath.getLengtheningSpeed (m/s) with the data's "
            "speeds; <muscle>_moment_arm_<coord> = Muscle.computeMomentArm(state, coord) (m, "
            "equals -dL/dq; coordinates: unlocked and not of the ground_pelvis joint, model order)",
        },
        f"{fixture}_path_points": {
            **common,
            "frames": list(PATH_POINT_FRAMES),
            "columns": "frame,muscle,point_index,name,body,x,y,z",
            "convention": "points of GeometryPath.getCurrentPath(state): inactive "
            "ConditionalPathPoints are left out, path order, point_index 0-based within the "
            "current path; body = parent frame name; x,y,z = "
            "AbstractPathPoint.getLocationInGround(state) (m)",
        },
        f"{fixture}_coordinates": {
            **common,
            "frames": list(FRAMES),
            "columns": "frame,time, then per coordinate (model order) <coord>,<coord>_speed",
            "convention": "Coordinate.getValue / getSpeedValue read back after setting (rad, m, "
            "rad/s, m/s); the script aborts if any value differs from the data",
        },
    }


def main() -> int:
    """Generate all kinematic fixtures; return the process exit code."""
    try:
        osim = import_opensim()
        out_dir = REPO_ROOT / OUT_DIR
        out_dir.mkdir(parents=True, exist_ok=True)
        for fixture, model_rel in MODELS:
            metas = generate_model_fixtures(osim, fixture, model_rel, out_dir)
            for stem, meta in metas.items():
                write_json(out_dir / f"{stem}.meta.json", meta)
            print(f"wrote {OUT_DIR}/{fixture}_*.csv ({len(FRAMES)} frames)")
    except FixtureError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
