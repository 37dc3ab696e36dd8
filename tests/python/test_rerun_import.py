"""`testbed run --record mcap` (issue #26) through Rerun's own MCAP importer:
`rerun mcap convert run.mcap -o run.rrd`, then the .rrd read back with the
rerun-sdk's chunk API. The conversion exits 0 and `rerun rrd verify` passes;
every MCAP topic is an entity; the testbed's protobuf groups (`testbed.Truth`
and the rest, which Rerun has no archetype for) land as one Arrow struct
column each, whose fields are the CSV's values bit for bit at every recorded
time; the `foxglove.FrameTransforms` on /tf land as Transform3D rows, one per
frame, holding each run's frame tree and the true pitch or angle (Rerun
keeps them as f32); the `foxglove.Log` events land as TextLogs at their
times; and a navigation run's `foxglove.LocationFix` tracks land as
GeoPoints. (Rerun 0.47 draws no `foxglove.SceneUpdate`: it keeps it as a
struct, which this checks it accepts.)

Skipped when the rerun-sdk (its Python package and the `rerun` CLI that its
wheel ships) is not installed."""

import csv
import math
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

rerun_chunk = pytest.importorskip("rerun.chunk", reason="rerun-sdk is not installed (pip install rerun-sdk)")
if not hasattr(rerun_chunk, "RrdReader"):
    pytest.skip("this rerun-sdk has no rerun.chunk.RrdReader (written against rerun-sdk 0.47)", allow_module_level=True)
import numpy as np  # noqa: E402  (both are rerun-sdk's own dependencies)
import pyarrow as pa  # noqa: E402

from conftest import ROOT, assert_tree_reaches_world, run_testbed  # noqa: E402

# Every topic of the bear's recording, and the groups among them that Rerun
# keeps as structs (the rest are /tf and /events).
BEAR_TOPICS = {"/truth", "/measurement", "/estimator", "/command", "/imu", "/mpc", "/tf", "/events", "/scene"}
# Each recording's frames below `world`.
FRAMES = {
    "bear": {"sim", "base", "body", "imu", "estimate/base", "estimate/body"},
    "rig": {"sim", "link", "estimate/link", "aware/link", "imu"},
    "navigation": {"ned", "body", "estimate/body"},
}
# One recording of each experiment that records MCAP: (testbed run's
# arguments, the run's folder under --out).
RECORDINGS = {
    "bear": (["scenarios/bear_impact.toml", "--variant", "imu_imm", "--record-every", "10"], "bear_impact/imu_imm"),
    "rig": (["scenarios/impact_at_0deg.toml"], "impact_at_0deg"),
    "navigation": (["scenarios/nav_gps_outage.toml", "--variant", "single_1"], "nav_gps_outage/single_1"),
}


@pytest.fixture(scope="module")
def rerun_cli():
    """The `rerun` executable that the rerun-sdk wheel ships (in the
    rerun_cli package beside it), else the first on PATH."""
    try:
        import rerun_cli as package

        bundled = pathlib.Path(package.__file__).resolve().parent / "rerun"
    except ImportError:
        bundled = None
    if bundled is not None and bundled.is_file() and os.access(bundled, os.X_OK):
        return str(bundled)
    found = shutil.which("rerun") or shutil.which("rerun", path=str(pathlib.Path(sys.executable).parent))
    if found is None:
        pytest.skip("the rerun CLI is not installed (it comes with pip install rerun-sdk)")
    return found


def run_rerun(cli, *args):
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, cwd=ROOT)


def read_rrd(path):
    """The .rrd's recording as plain Python: its schema, each entity's struct
    messages by log time (ns), the Transform3D rows and the TextLog rows."""
    store = rerun_chunk.RrdReader(path).store()
    groups, transforms, logs = {}, [], []
    for chunk in store.stream():
        if chunk.is_static:  # the MCAP channel/schema/statistics records
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column("message_log_time").cast(pa.int64()).to_pylist()
        messages = [n for n in names if n.startswith("testbed.") and n.endswith(":message")]
        if messages:
            (column,) = messages
            entity = groups.setdefault(chunk.entity_path, {})
            for t, value in zip(times, batch.column(column).to_pylist()):
                (message,) = value
                assert t not in entity, (chunk.entity_path, t)
                entity[t] = message
        if "Transform3D:child_frame" in names:
            columns = [batch.column(f"Transform3D:{c}").to_pylist() for c in ("parent_frame", "child_frame", "translation", "quaternion")]
            for t, *values in zip(times, *columns):
                parent, child, translation, quaternion = (v[0] for v in values)
                transforms.append((chunk.entity_path, t, parent, child, translation, quaternion))
        if "TextLog:text" in names:
            for t, level, text in zip(times, batch.column("TextLog:level").to_pylist(), batch.column("TextLog:text").to_pylist()):
                logs.append((chunk.entity_path, t, level[0], text[0]))
    return store.schema(), groups, transforms, logs


def geo_points(path, entity):
    """The (lat, lon) of every GeoPoints row on `entity`, by log time."""
    points = {}
    for chunk in rerun_chunk.RrdReader(path).store().stream():
        if chunk.is_static or chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if "GeoPoints:positions" not in batch.schema.names:
            continue
        times = batch.column("message_log_time").cast(pa.int64()).to_pylist()
        for t, value in zip(times, batch.column("GeoPoints:positions").to_pylist()):
            (point,) = value
            points[t] = tuple(point)
    return points


@pytest.fixture(scope="module", params=sorted(RECORDINGS))
def converted(request, tmp_path_factory, rerun_cli):
    args, folder = RECORDINGS[request.param]
    out = tmp_path_factory.mktemp(f"rerun_{request.param}")
    run_testbed("run", ROOT / args[0], *args[1:], "--out", out, "--record", "mcap")
    folder = out / folder
    rrd = folder / "run.rrd"
    conversion = run_rerun(rerun_cli, "mcap", "convert", folder / "run.mcap", "-o", rrd, "--application-id", "testbed")
    verification = run_rerun(rerun_cli, "rrd", "verify", rrd) if rrd.is_file() else None
    with open(folder / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return request.param, conversion, verification, rows, read_rrd(rrd) if rrd.is_file() else None, rrd


def test_the_conversion_exits_zero_and_the_rrd_verifies(converted):
    _, conversion, verification, _, recording, _ = converted
    assert conversion.returncode == 0, conversion.stderr
    assert recording is not None, "no run.rrd"
    assert verification.returncode == 0, verification.stderr


def test_every_csv_column_is_one_struct_field_with_the_csvs_value_at_every_time(converted):
    name, _, _, rows, (schema, groups, _, _), _ = converted
    # Each testbed group is an entity whose one component is its protobuf
    # message as a struct, named for the schema (testbed.Truth:message ...).
    for entity in groups:
        (archetype,) = {c.archetype for c in schema.component_columns() if c.entity_path == entity and not c.is_static}
        assert archetype.startswith("testbed."), (entity, archetype)
    if name == "bear":
        assert BEAR_TOPICS - {"/tf", "/events", "/scene"} == set(groups), set(groups)
    fields = {}
    for entity, messages in groups.items():
        for field in next(iter(messages.values())):
            assert field not in fields, f"{field} in {entity} and {fields.get(field)}"
            fields[field] = entity
    assert set(fields) == set(rows[0]), set(fields) ^ set(rows[0])
    # One message per CSV row, at the row's time, every value bit for bit and
    # an empty cell a null.
    by_time = {round(float(row["t_s"]) * 1e9): row for row in rows}
    assert len(by_time) == len(rows)
    for entity, messages in groups.items():
        assert set(messages) == set(by_time), entity
        for t, message in messages.items():
            row = by_time[t]
            for field, value in message.items():
                expected = None if row[field] == "" else float(row[field])
                assert value == expected, (entity, t, field, value, row[field])


def test_the_frame_transforms_are_transform3d_rows_of_a_connected_tree(converted):
    name, _, _, rows, (schema, _, transforms, _), _ = converted
    assert "/tf" in schema.entity_paths()
    assert {e for e, *_ in transforms} == {"/tf"}
    frames = {}
    for _, t, parent, child, translation, quaternion in transforms:
        frames.setdefault(t, {})[child] = (parent, translation, quaternion)
    assert len(frames) == len(rows)
    for t in sorted(frames)[::500]:
        parents = {child: parent for child, (parent, _, _) in frames[t].items()}
        assert_tree_reaches_world(parents)
        # The striking ball's frame from its launch on.
        assert set(parents) - {"striker"} == FRAMES[name], set(parents) ^ FRAMES[name]
    # Rerun stores Transform3D as f32: the body (the rig's link) turns by the
    # true pitch (angle) to f32 precision, and the BEAR's base sits at the
    # CSV's true ZMP rounded to f32.
    times = sorted(frames)
    for k in (0, 800, 2500):
        if name == "navigation":
            break
        row = rows[k]
        if name == "bear":
            _, _, (x, y, z, w) = frames[times[k]]["body"]
            expected, angle = 90.0 - float(row["theta_true_deg"]), -2.0 * math.degrees(math.atan2(z, w))
            _, translation, _ = frames[times[k]]["base"]
            assert translation[0] == np.float32(float(row["x_zmp_true_m"])), (k, translation, row["x_zmp_true_m"])
        elif name == "rig":
            _, _, (x, y, z, w) = frames[times[k]]["link"]
            expected, angle = float(row["theta_true_deg"]), 2.0 * math.degrees(math.atan2(z, w))
        assert abs(angle - expected) < 1e-4, (k, angle, expected)


def test_the_events_are_textlogs_at_their_times(converted):
    name, _, _, _, (schema, _, _, logs), _ = converted
    # In time order: the rig's strike is found, and logged, after the run.
    logs = sorted(logs, key=lambda log: log[1])
    assert any(c.entity_path == "/events" and c.archetype == "rerun.archetypes.TextLog" for c in schema.component_columns())
    if name == "bear":
        assert logs == [("/events", 10_000_000_000, "INFO", "strike: 5 kg at -8 m/s along x")]
    elif name == "rig":
        assert [(t, text.split(":")[0]) for _, t, _, text in logs][2:] == [
            (1_000_000_000, "release"),
            (logs[3][1], "strike"),
            (6_200_000_000, "pin out of the hole at 0°"),
        ]
    else:
        assert [(t, text) for _, t, _, text in logs] == [(40_000_000_000, "GPS outage: no fix for 20 s"), (60_000_000_000, "GPS back")]


def test_the_gps_fixes_are_geopoints_at_the_csvs_positions(converted):
    name, _, _, rows, _, rrd = converted
    if name != "navigation":
        return
    points = geo_points(rrd, "/location/gps")
    fixes = {round(float(r["t_s"]) * 1e9): r for r in rows if r["latitude_gps_deg"] != ""}
    assert set(points) == set(fixes) and len(points) == 61
    for t, (lat, lon) in points.items():
        assert (lat, lon) == (float(fixes[t]["latitude_gps_deg"]), float(fixes[t]["longitude_gps_deg"]))
    assert len(geo_points(rrd, "/location/true")) == len(rows)
