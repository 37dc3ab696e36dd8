"""`testbed run --record mcap` (issue #26): the recording read back with the
official MCAP reader and Foxglove's Protobuf decoding. Every group decodes,
every channel holds one message per recorded sample over the run, every CSV
column is a field exactly once, the values are the CSV's, the frame tree is
connected, the true body's pose is the CSV's pitch, and the strike sits at
its time."""

import csv
import json
import math

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from conftest import ROOT, assert_tree_reaches_world, run_testbed


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcap")
    run_testbed("run", ROOT / "scenarios" / "bear_impact.toml", "--variant", "imu_imm", "--out", out, "--record", "mcap", "--record-every", "10")
    folder = out / "bear_impact" / "imu_imm"
    with open(folder / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with open(folder / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        messages = [(channel.topic, message.log_time, proto) for _, channel, message, proto in reader.iter_decoded_messages()]
    return rows, summary, messages


def by_topic(messages, topic):
    return [(t, m) for top, t, m in messages if top == topic]


def test_every_channel_decodes_with_a_message_per_recorded_sample(recorded):
    rows, summary, messages = recorded
    counts = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
    groups = {"/truth", "/measurement", "/estimator", "/command", "/imu", "/mpc", "/tf"}
    assert groups <= set(counts), counts
    # 40 s at 1 ms, every tenth sample: the CSV's 4001 rows, 0 to 40 s.
    assert len(rows) == 4001
    for topic in groups:
        assert counts[topic] == len(rows), topic
        times = [t for t, _ in by_topic(messages, topic)]
        assert (min(times), max(times)) == (0, 40_000_000_000), topic


def test_every_csv_column_is_one_field_with_the_csvs_value(recorded):
    rows, summary, messages = recorded
    fields = {}
    for topic in {t for t, _, _ in messages if t not in ("/tf", "/events", "/scene")}:
        _, first = by_topic(messages, topic)[0]
        for f in first.DESCRIPTOR.fields:
            assert f.name not in fields, f"{f.name} in {topic} and {fields.get(f.name)}"
            fields[f.name] = topic
    assert set(fields) == set(rows[0]), set(fields) ^ set(rows[0])
    # The values bit for bit at t = 10 s (row 1000), an empty cell absent.
    at = 10_000_000_000
    row = rows[1000]
    assert float(row["t_s"]) == 10.0
    for topic in set(fields.values()):
        (message,) = [m for t, m in by_topic(messages, topic) if t == at]
        for name in [n for n, top in fields.items() if top == topic]:
            if row[name] == "":
                assert not message.HasField(name), name
            else:
                assert getattr(message, name) == float(row[name]), name


def test_the_frame_tree_is_connected_and_the_body_turns_by_the_true_pitch(recorded):
    rows, _, messages = recorded
    tf = by_topic(messages, "/tf")
    for t, m in tf[::500]:
        parents = {x.child_frame_id: x.parent_frame_id for x in m.transforms}
        assert_tree_reaches_world(parents)
        assert {"body", "estimate/body", "imu"} <= set(parents)
    for k in (0, 1000, 2500):
        t, m = tf[k]
        (body,) = [x for x in m.transforms if x.child_frame_id == "body"]
        pitch_deg = 90.0 - float(rows[k]["theta_true_deg"])
        angle = -2.0 * math.degrees(math.atan2(body.rotation.z, body.rotation.w))
        assert abs(angle - pitch_deg) < 1e-9, (k, angle, pitch_deg)
        (base,) = [x for x in m.transforms if x.child_frame_id == "base"]
        assert base.translation.x == float(rows[k]["x_zmp_true_m"])


def test_the_strike_is_an_event_at_its_time(recorded):
    _, _, messages = recorded
    events = by_topic(messages, "/events")
    assert [(t, m.message) for t, m in events] == [(10_000_000_000, "strike: 5 kg at -8 m/s along x")]


def test_a_fall_is_an_event_at_the_summarys_time(tmp_path):
    # The PD law fed the true states straight falls after the strike.
    run_testbed("run", ROOT / "scenarios" / "bear_impact.toml", "--variant", "oracle_pd", "--out", tmp_path, "--record", "mcap")
    folder = tmp_path / "bear_impact" / "oracle_pd"
    fall_s = json.loads((folder / "summary.json").read_text())["fall_time_s"]
    with open(folder / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        events = [(m.log_time, p.message) for _, c, m, p in reader.iter_decoded_messages(topics=["/events"])]
    assert events[0] == (10_000_000_000, "strike: 5 kg at -8 m/s along x")
    (t, text), = [e for e in events if e[1].startswith("fall:")]
    assert t == round(fall_s * 1e9), (t, fall_s)


def scene_updates(messages):
    return [(t, m) for t, m in by_topic(messages, "/scene")]


def frames_at(messages, k):
    """The frame tree of the k-th /tf message: child -> (parent, transform)."""
    _, m = by_topic(messages, "/tf")[k]
    return {x.child_frame_id: (x.parent_frame_id, x) for x in m.transforms}


def test_the_bear_is_drawn_true_and_estimated_on_frames_of_the_tree(recorded):
    rows, _, messages = recorded
    ((t, scene),) = scene_updates(messages)
    assert t == 0
    entities = {e.id: e for e in scene.entities}
    assert {"body/body", "body/link", "base/base", "imu/case", "estimate/body/body", "estimate/body/link", "striker/ball"} <= set(entities)
    # Every entity on a frame of the tree; the ball's from its launch, 0.2 s
    # before the strike at 10 s, when the CSV has its position.
    launched = next(k for k, r in enumerate(rows) if r["striker_x_true_m"] != "")
    assert 9.79 <= float(rows[launched]["t_s"]) <= 9.81, rows[launched]["t_s"]
    assert "striker" not in frames_at(messages, launched - 1)
    frames = frames_at(messages, launched)
    for e in entities.values():
        assert e.frame_locked and e.frame_id in frames, e.id
    # At the strike the ball touches the body: their centres 0.15 + 0.05 m apart.
    k = next(k for k, r in enumerate(rows) if float(r["t_s"]) == 10.0)
    _, ball = frames_at(messages, k)["striker"]
    x_cm, l = float(rows[k]["x_cm_true_m"]), 1.0
    lean = math.asin((x_cm - float(rows[k]["x_zmp_true_m"])) / l)
    gap = math.hypot(ball.translation.x - x_cm, ball.translation.y - l * math.cos(lean))
    assert gap == pytest.approx(0.2, abs=2e-3), gap
    # The body's collider (struck, it has one) at the top of the link, the
    # link drawn from the hinge up to it.
    (ball,) = entities["body/body"].spheres
    (link,) = entities["body/link"].cylinders
    assert ball.size.x == pytest.approx(0.3) and ball.pose.position.y == pytest.approx(link.size.z)
    assert link.pose.position.y == pytest.approx(link.size.z / 2)
    # The estimate's copy is the same solid, translucent.
    assert entities["estimate/body/body"].spheres[0].size == ball.size
    assert entities["estimate/body/body"].spheres[0].color.a < 1.0 == ball.color.a


def recording(out, scenario, folder, *args):
    """`testbed run SCENARIO --record mcap` into `out`: the CSV's rows, the
    summary and every message of run.mcap as (topic, log time, message)."""
    run_testbed("run", ROOT / "scenarios" / scenario, *args, "--out", out, "--record", "mcap")
    folder = out / folder
    with open(folder / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    summary = json.loads((folder / "summary.json").read_text())
    with open(folder / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        messages = [(c.topic, m.log_time, p) for _, c, m, p in reader.iter_decoded_messages()]
    return rows, summary, messages


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    return recording(tmp_path_factory.mktemp("mcap_rig"), "impact_at_0deg.toml", "impact_at_0deg")


def test_the_rig_link_turns_by_the_true_angle_and_its_imu_frames_by_theirs(rig):
    rows, _, messages = rig
    assert len(by_topic(messages, "/tf")) == len(rows)
    for k in (0, 1200, 1300, 3000, 8000):
        frames = frames_at(messages, k)
        for child, column in (("link", "theta_true_deg"), ("estimate/link", "theta_imu_deg"), ("aware/link", "theta_imu_aware_deg")):
            parent, x = frames[child]
            angle = 2.0 * math.degrees(math.atan2(x.rotation.z, x.rotation.w))
            assert parent == "sim" and abs(angle - float(rows[k][column])) < 1e-12, (k, child, angle, rows[k][column])
        assert frames["imu"][0] == "link" and frames["sim"][0] == "world"


def test_the_rig_scene_draws_the_pin_while_it_stands_and_the_schedule_as_events(rig):
    _, summary, messages = rig
    scenes = scene_updates(messages)
    pins = [(t, sorted(e.id for e in m.entities if e.id.startswith("sim/pin"))) for t, m in scenes]
    # Drawn in at 0 s (with the hold), out when it is pulled at 6.2 s.
    assert pins[-2:] == [(0, ["sim/pin_0"]), (6_200_000_000, [])], pins
    for _, m in scenes:
        assert [d.type for d in m.deletions] == [1], "each update replaces the scene"
        ids = {e.id for e in m.entities}
        assert {"link/link", "link/shelf", "link/imu_case", "estimate/link/link", "aware/link/link"} <= ids
    (pin,) = [e for e in scenes[-2][1].entities if e.id == "sim/pin_0"][0].cylinders
    # A 1/4-inch pin in the hole 0.1524 m below the pivot.
    assert pin.size.x == pytest.approx(0.00635) and pin.pose.position.y == pytest.approx(-0.1524)
    events = [(t, m.message) for t, m in by_topic(messages, "/events")]
    assert [text.split(":")[0] for _, text in events] == ["hold", "pin in the hole at 0°", "release", "strike", "pin out of the hole at 0°"]
    (strike_ns,) = [t for t, text in events if text.startswith("strike")]
    assert strike_ns == round(summary["impact_time_s"] * 1e9)


@pytest.fixture(scope="module")
def navigation(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcap_nav")
    return recording(out, "nav_gps_outage.toml", "nav_gps_outage/single_1", "--variant", "single_1")


def test_navigation_records_both_tracks_the_fixes_and_the_outage(navigation):
    rows, summary, messages = navigation
    by_time = {round(float(r["t_s"]) * 1e9): r for r in rows}
    for topic, tag in (("/location/true", "true"), ("/location/estimate", "est")):
        fixes = by_topic(messages, topic)
        assert len(fixes) == len(rows), topic
        for t, fix in fixes[::100]:
            row = by_time[t]
            assert (fix.latitude, fix.longitude, fix.altitude) == tuple(float(row[f"{a}_{tag}_{u}"]) for a, u in (("latitude", "deg"), ("longitude", "deg"), ("height", "m")))
    # One LocationFix per fix the filter took (the summary counts those of
    # the scored stretch), none in the outage.
    gps = by_topic(messages, "/location/gps")
    assert len(gps) == sum(r["latitude_gps_deg"] != "" for r in rows) == 61
    assert summary["gps_fixes"] == sum(1 for t, _ in gps if t >= 20e9)  # score_from_s = 20
    assert not [t for t, _ in gps if 40e9 < t < 60e9]
    for t, fix in gps:
        assert fix.latitude == float(by_time[t]["latitude_gps_deg"])
    events = [(t, m.message) for t, m in by_topic(messages, "/events")]
    assert events == [(40_000_000_000, "GPS outage: no fix for 20 s"), (60_000_000_000, "GPS back")]


def test_navigation_frames_put_the_solution_off_the_reference_by_its_error(navigation):
    rows, _, messages = navigation
    assert len(by_topic(messages, "/tf")) == len(rows)
    for k in (0, 300, 500, 800):
        frames = frames_at(messages, k)
        assert frames["ned"][0] == "world" and frames["body"][0] == frames["estimate/body"][0] == "ned"
        truth, estimate = frames["body"][1].translation, frames["estimate/body"][1].translation
        for axis, a, b in (("north", truth.x, estimate.x), ("east", truth.y, estimate.y), ("down", truth.z, estimate.z)):
            # Both offsets from the start, against the CSV's error between them
            # (the radii at the start, not at the reference: a millimetre off
            # over the run's few hundred metres).
            assert b - a == pytest.approx(float(rows[k][f"position_{axis}_error_m"]), abs=1e-3), (k, axis)
    ((_, scene),) = scene_updates(messages)
    assert {e.id: e.frame_id for e in scene.entities} == {"body/vehicle": "body", "estimate/body/vehicle": "estimate/body"}


def test_a_fault_and_the_fdis_exclusion_are_events(tmp_path):
    rows, _, messages = recording(tmp_path, "bear_redundant.toml", "bear_redundant/array_gyro_bias_fdi", "--variant", "array_gyro_bias_fdi")
    excluded = [r for r in rows if r["fdi_gyro_excluded"] not in ("", "0")]
    assert excluded, "the FDI excludes the faulty gyro"
    first_ns = round(float(excluded[0]["t_s"]) * 1e9)
    events = [(t, m.message) for t, m in by_topic(messages, "/events")]
    assert events == [(20_000_000_000, "fault: array1 gyro z bias_step"), (first_ns, "FDI: gyro axes excluded: array1 z")]
    assert 20e9 < first_ns < 20.1e9, "isolated within 0.1 s"
