import copy
import json
import math
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from PIL import Image

from scara import Scara
from tests.tpp.bad_scenarios import BAD_CASES, BASE, IMAGE_CASES, scenario_text, write_image_case
from tpp.errors import ScenarioError, TppError
from tpp.load import dump_scenario, load_scenario, parse_scenario
from tpp.plane.free import why_not_free
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario
from tpp.problem.scenario_file import read_occupancy


def write(tmp_path: Path, text: str, name: str = "scenario.json") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(call, *args, **kwargs) -> str:
    with pytest.raises(ScenarioError) as info:
        call(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message and "\r" not in message, message
    return message


def png_bytes(pixels: np.ndarray, color_type: int, bit_depth: int) -> bytes:
    """Encode a PNG by hand (Pillow cannot write 16-bit colour): ``pixels`` (rows, cols[, ch])."""
    rows, cols = pixels.shape[:2]
    dtype = ">u2" if bit_depth == 16 else "u1"
    raw = b"".join(b"\x00" + pixels[r].astype(dtype).tobytes() for r in range(rows))

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", cols, rows, bit_depth, color_type, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


# Bad input ----------------------------------------------------------------------------------------
def test_there_are_many_distinct_bad_cases():
    ids = [case_id for case_id, _, _ in BAD_CASES]
    assert len(ids) >= 35
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize(("case_id", "text", "expect"), BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_case_is_rejected_with_a_one_line_message_naming_the_field(
    tmp_path, case_id, text, expect
):
    message = error_of(load_scenario, write(tmp_path, text))
    assert expect in message


@pytest.mark.parametrize(("case_id", "expect"), IMAGE_CASES, ids=[c[0] for c in IMAGE_CASES])
def test_bad_image_case_is_rejected(tmp_path, case_id, expect):
    message = error_of(load_scenario, write_image_case(case_id, tmp_path / case_id))
    assert expect in message


def test_scenario_error_is_a_value_error_and_a_toolkit_error(tmp_path):
    with pytest.raises(ValueError, match="empty file"):
        load_scenario(write(tmp_path, ""))
    assert issubclass(ScenarioError, TppError)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({("obstacles", 0, "radius"): -0.1}, "obstacles[0].radius: must be > 0, got -0.1"),
        ({("map", "size", 0): "0.6"}, 'map.size[0]: expected a number, got "0.6"'),
        ({("goal",): [0.7, 0.1]}, "goal: (0.7, 0.1) is outside the map [0, 0.6] x [0, 0.6]"),
        ({("start",): [0.3, 0.3]}, "start: (0.3, 0.3) is inside obstacles[0]"),
        (
            {("start",): [0.3, 0.37]},
            "start: (0.3, 0.37) is inside the safety margin of obstacles[0] "
            "(distance 0.03 m < 0.04 m)",
        ),
        (
            {("goal",): [0.05, 0.05]},
            "goal: (0.05, 0.05) is unreachable by the arm (radius 0.0707107 m < 0.201192 m)",
        ),
        ({("start",): [0.42, 0.33]}, "goal: (0.42, 0.33) is equal to start (0.42, 0.33)"),
        ({("colour",): 1}, "colour: unknown key"),
        ({("map", "origin"): None}, "map.origin: null is not a value"),
        (
            {("map", "resolution"): float("nan")},
            "map.resolution: expected a finite number, got NaN",
        ),
    ],
)
def test_messages_read_as_the_contract_shows(tmp_path, changes, message):
    assert error_of(load_scenario, write(tmp_path, scenario_text(changes))).startswith(message)


def test_start_is_named_before_goal_and_the_nearest_obstacle_is_named():
    obj = copy.deepcopy(BASE)
    obj["obstacles"].append({"type": "circle", "center": [0.3, 0.36], "radius": 0.005})
    obj["start"] = [0.3, 0.37]  # 3 cm from obstacles[0], 5 mm from obstacles[3]
    obj["goal"] = [0.05, 0.05]
    message = error_of(parse_scenario, obj)
    assert message.startswith("start:") and "obstacles[3]" in message


def test_the_joint_limits_are_named_when_the_radius_is_fine():
    obj = copy.deepcopy(BASE)
    obj["map"] = {"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]}
    obj["start"] = [-0.6, -0.01]
    assert "joint angles beyond the limits" in error_of(parse_scenario, obj)


def test_a_dark_pixel_makes_a_nearby_start_not_free(tmp_path):
    path = write_image_case("start_near_dark_pixel", tmp_path)
    message = error_of(load_scenario, path)
    assert message.startswith("start: (0.15, 0.15) is inside the safety margin of a dark pixel")
    assert "distance 0.01 m" in message


def test_non_utf8_and_unreadable_files_are_scenario_errors(tmp_path):
    bad = tmp_path / "latin1.json"
    bad.write_bytes(scenario_text({("name",): "@"}).encode().replace(b"@", b"caf\xe9"))
    assert "not UTF-8" in error_of(load_scenario, bad)
    assert "cannot read" in error_of(load_scenario, tmp_path / "absent.json")
    assert "cannot read" in error_of(load_scenario, tmp_path)


@pytest.mark.parametrize(
    "obj", [None, [], "scenario", 1.5, {"version": 1.0}, {"version": np.int64(1)}]
)
def test_parse_rejects_objects_that_are_not_version_1_scenarios(obj):
    message = error_of(parse_scenario, obj)
    assert message.startswith(("scenario:", "version:"))


def test_parse_rejects_numbers_given_as_numpy_booleans():
    obj = copy.deepcopy(BASE)
    obj["safety_margin"] = np.True_
    assert error_of(parse_scenario, obj).startswith("safety_margin: expected a number")


def test_start_and_goal_must_be_free_for_the_robot_given():
    obj = copy.deepcopy(BASE)
    parse_scenario(obj)
    short_arm = Scara(l1_m=0.2, l2_m=0.15)
    assert error_of(parse_scenario, obj, robot=short_arm).startswith("goal:")


# Good input ---------------------------------------------------------------------------------------
def test_the_contract_example_loads_with_its_values(tmp_path):
    scenario = load_scenario(write(tmp_path, scenario_text()))
    assert scenario == Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01, origin=(0.0, 0.0)),
        safety_margin_m=0.04,
        start=(0.15, 0.15),
        goal=(0.42, 0.33),
        obstacles=(
            Circle(center=(0.3, 0.3), radius_m=0.04),
            Rectangle(center=(0.45, 0.15), size=(0.08, 0.05), angle_rad=0.3),
            Polygon(vertices_m=((0.1, 0.4), (0.18, 0.42), (0.14, 0.5))),
        ),
        name="example",
    )
    assert scenario.map.shape == (60, 60)
    assert scenario.occupancy is None and scenario.map_image is None
    assert all(isinstance(v, float) for v in (*scenario.start, *scenario.map.size))


def test_optional_keys_take_their_defaults():
    obj = {
        "version": 1,
        "map": {"size": [1, 0.5], "resolution": 0.1},
        "safety_margin": 0.02,
        "start": [0.3, 0.3],
        "goal": [0.5, 0.2],
    }
    scenario = parse_scenario(obj)
    assert scenario.name is None and scenario.obstacles == () and scenario.map_image is None
    assert scenario.map.origin == (0.0, 0.0)
    assert scenario.map.shape == (5, 10)
    obj["obstacles"] = [{"type": "rectangle", "center": [0.7, 0.4], "size": [0.1, 0.1]}]
    assert parse_scenario(obj).obstacles == (Rectangle(center=(0.7, 0.4), size=(0.1, 0.1)),)
    assert parse_scenario(obj).obstacles[0].angle_rad == 0.0


def test_map_size_within_1e_9_of_whole_cells_is_accepted():
    obj = copy.deepcopy(BASE)
    obj["map"] = {"size": [0.6 * (1 + 5e-10), 0.3], "resolution": 0.01}
    obj["goal"] = [0.42, 0.25]
    assert parse_scenario(obj).map.shape == (30, 60)
    obj["map"]["size"][0] = 0.6 * (1 + 5e-9)
    assert error_of(parse_scenario, obj).startswith("map.size[0]:")


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + scenario_text().encode())
    assert load_scenario(path).name == "example"


def test_parse_does_not_modify_its_input():
    obj = copy.deepcopy(BASE)
    obj["map_image"] = "no-such-file.png"
    before = copy.deepcopy(obj)
    with pytest.raises(ScenarioError):
        parse_scenario(obj)
    del obj["map_image"], before["map_image"]
    parse_scenario(obj)
    assert obj == before
    assert json.dumps(obj) == json.dumps(before)


def test_parse_accepts_tuples_as_well_as_lists():
    obj = copy.deepcopy(BASE)
    obj["start"] = (0.15, 0.15)
    assert parse_scenario(obj).start == (0.15, 0.15)


def test_a_start_on_the_margin_is_free():
    obj = copy.deepcopy(BASE)
    obj["start"] = [0.3, 0.38]  # exactly radius + margin above the circle's centre
    obj["safety_margin"] = 0.04
    scenario = parse_scenario(obj)
    assert float(ObstacleField.from_scenario(scenario).distance(scenario.start)) >= 0.04
    assert why_not_free(scenario, (0.3, 0.3799)) is not None


def test_points_on_the_map_border_within_tolerance_are_inside():
    obj = copy.deepcopy(BASE)
    obj["goal"] = [0.6 + 5e-7, 0.1]
    assert parse_scenario(obj).goal == (0.6 + 5e-7, 0.1)
    obj["goal"] = [0.6 + 2e-6, 0.1]
    assert "outside the map" in error_of(parse_scenario, obj)


# Map images ---------------------------------------------------------------------------------------
def image_scenario(tmp_path: Path, pixels: np.ndarray | None = None, **kwargs) -> Path:
    """A 6 x 6 cm-cell map (0.6 m) whose image is written by the caller or from ``pixels``."""
    changes = {("map_image",): "maps/map.png", ("map", "resolution"): 0.1, ("obstacles",): []}
    (tmp_path / "maps").mkdir(exist_ok=True)
    if pixels is not None:
        Image.fromarray(pixels, **kwargs).save(tmp_path / "maps" / "map.png")
    return write(tmp_path, scenario_text(changes))


# Values just either side of half of full scale; row 0 (top) holds the dark ones.
GREY8 = np.array([[0, 127, 100, 0, 0, 0], *[[128, 255, 200, 128, 255, 255]] * 5], dtype=np.uint8)
EXPECTED = np.zeros((6, 6), dtype=bool)
EXPECTED[0, :] = True


@pytest.mark.parametrize(
    "pixels",
    [
        pytest.param(GREY8, id="grey8"),
        pytest.param((GREY8.astype(np.uint16) * 257) - (GREY8 == 128), id="grey16"),
        pytest.param(np.repeat(GREY8[..., None], 3, axis=2), id="rgb"),
        pytest.param(
            np.dstack([np.repeat(GREY8[..., None], 3, axis=2), np.zeros((6, 6), np.uint8)]),
            id="rgba-transparent",
        ),
        pytest.param(np.dstack([GREY8, np.full((6, 6), 255, np.uint8)]), id="grey-alpha"),
    ],
)
def test_image_occupancy_is_decoded_row_0_at_the_top(tmp_path, pixels):
    scenario = load_scenario(image_scenario(tmp_path, pixels))
    assert scenario.map_image == "maps/map.png"
    assert scenario.occupancy is not None and scenario.occupancy.dtype == np.bool_
    np.testing.assert_array_equal(scenario.occupancy, EXPECTED)


def test_16_bit_grey_threshold_is_exact(tmp_path):
    pixels = np.full((6, 6), 65535, dtype=np.uint16)
    pixels[0, :3] = [0, 32767, 32768]
    path = tmp_path / "grey16.png"
    Image.fromarray(pixels).save(path)
    with Image.open(path) as im:
        assert im.mode in ("I;16", "I")  # what Pillow makes of a 16-bit grey PNG
    occupancy = read_occupancy(path)
    assert occupancy[0, :3].tolist() == [True, True, False]
    assert occupancy.sum() == 2


def test_rgb_luminance_is_the_mean_of_the_channels(tmp_path):
    pixels = np.full((6, 6, 3), 255, dtype=np.uint8)
    pixels[0, 0] = [127, 127, 128]  # mean 127.3: dark
    pixels[0, 1] = [127, 128, 128]  # mean 127.7: light
    pixels[0, 2] = [255, 0, 0]  # mean 85: dark
    pixels[0, 3] = [255, 255, 0]  # mean 170: light
    path = tmp_path / "rgb.png"
    Image.fromarray(pixels).save(path)
    assert read_occupancy(path)[0, :4].tolist() == [True, False, True, False]


@pytest.mark.parametrize(("color_type", "channels"), [(0, 1), (2, 3), (4, 2), (6, 4)])
def test_hand_encoded_16_bit_pngs_of_every_colour_type(tmp_path, color_type, channels):
    grey = np.full((6, 6), 65535, dtype=np.uint16)
    grey[0, :] = [0, 32767, 20000, 32767, 1, 0]
    grey[1, 0] = 32768
    pixels = np.repeat(grey[..., None], channels, axis=2)
    if channels in (2, 4):
        pixels[..., -1] = 0  # alpha is ignored
    path = tmp_path / "map16.png"
    path.write_bytes(png_bytes(pixels.squeeze(), color_type, 16))
    np.testing.assert_array_equal(read_occupancy(path), EXPECTED)


def test_palette_and_bilevel_images(tmp_path):
    palette = Image.fromarray(GREY8).convert("P")
    palette.info["transparency"] = 0
    palette.save(tmp_path / "p.png")
    np.testing.assert_array_equal(read_occupancy(tmp_path / "p.png"), EXPECTED)
    Image.fromarray(~EXPECTED).save(tmp_path / "bits.png")
    with Image.open(tmp_path / "bits.png") as im:
        assert im.mode == "1"
    np.testing.assert_array_equal(read_occupancy(tmp_path / "bits.png"), EXPECTED)


def test_image_pixels_are_square_obstacles_at_their_cells(tmp_path):
    pixels = np.full((6, 6), 255, dtype=np.uint8)
    pixels[0, 0] = 0  # top-left cell: [0, 0.1] x [0.5, 0.6]
    scenario = load_scenario(image_scenario(tmp_path, pixels))
    field = ObstacleField.from_scenario(scenario)
    np.testing.assert_allclose(
        field.distance([[0.05, 0.55], [0.15, 0.55], [0.05, 0.05]]), [0.0, 0.05, 0.45], atol=1e-12
    )


def test_image_path_is_relative_to_the_scenario_file_not_the_cwd(tmp_path, monkeypatch):
    path = image_scenario(tmp_path, GREY8)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert load_scenario(path).occupancy is not None
    obj = json.loads(path.read_text())
    assert "map_image" in error_of(parse_scenario, obj)
    assert parse_scenario(obj, base_dir=tmp_path).occupancy is not None
    monkeypatch.chdir(tmp_path)
    assert parse_scenario(obj).occupancy is not None


def test_shape_mismatch_names_both_shapes(tmp_path):
    path = image_scenario(tmp_path, np.full((6, 7), 255, dtype=np.uint8))
    message = error_of(load_scenario, path)
    assert "(6, 7)" in message and "(6, 6)" in message


# Writing ------------------------------------------------------------------------------------------
def test_dump_then_load_round_trips_equal(tmp_path):
    original = load_scenario(write(tmp_path, scenario_text(), "in.json"))
    out = tmp_path / "out.json"
    dump_scenario(original, out)
    assert load_scenario(out) == original
    assert json.loads(out.read_text()) == original.to_json()


def test_dump_round_trips_the_image_path_and_occupancy(tmp_path):
    original = load_scenario(image_scenario(tmp_path, GREY8))
    dump_scenario(original, tmp_path / "copy.json")
    again = load_scenario(tmp_path / "copy.json")
    assert again == original and again.map_image == "maps/map.png"
    np.testing.assert_array_equal(again.occupancy, original.occupancy)


def test_dump_replaces_an_existing_file_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "out.json"
    out.write_text("old")
    os.chmod(out, 0o640)
    dump_scenario(load_scenario(write(tmp_path, scenario_text(), "in.json")), out)
    assert load_scenario(out).name == "example"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json", "out.json"]
    assert out.stat().st_mode & 0o777 == 0o640


def test_dump_to_a_missing_directory_raises_and_writes_nothing(tmp_path):
    scenario = load_scenario(write(tmp_path, scenario_text()))
    with pytest.raises(OSError):
        dump_scenario(scenario, tmp_path / "no" / "such" / "dir.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scenario.json"]


coord = st.floats(min_value=0.0, max_value=0.6, allow_nan=False)


@st.composite
def random_scenarios(draw) -> Scenario:
    obstacles = []
    for _ in range(draw(st.integers(0, 4))):
        center = (draw(coord), draw(coord))
        if draw(st.booleans()):
            obstacles.append(Circle(center=center, radius_m=draw(st.floats(1e-4, 0.08))))
        else:
            size = (draw(st.floats(1e-4, 0.1)), draw(st.floats(1e-4, 0.1)))
            obstacles.append(Rectangle(center, size, draw(st.floats(-math.pi, math.pi))))
    res = draw(st.sampled_from([0.01, 0.02, 0.05]))
    margin = draw(st.floats(1e-3, 0.05))
    draft = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=res),
        safety_margin_m=margin,
        start=(0.0, 0.0),
        goal=(0.0, 0.0),
        obstacles=tuple(obstacles),
        name=draw(st.none() | st.text(max_size=8)),
    )
    points = draw(st.lists(st.tuples(coord, coord), min_size=2, max_size=12, unique=True))
    free = [p for p in points if why_not_free(draft, p) is None]
    assume(len(free) >= 2 and math.dist(free[0], free[1]) > 1e-6)  # start == goal is bad input
    return Scenario(**{**draft.__dict__, "start": free[0], "goal": free[1]})


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(scenario=random_scenarios())
def test_random_valid_scenarios_round_trip_through_dump_and_load(tmp_path, scenario):
    path = tmp_path / "random.json"
    dump_scenario(scenario, path)
    loaded = load_scenario(path)
    assert loaded == scenario, f"reproduce with: {scenario!r}"
    assert parse_scenario(scenario.to_json()) == scenario


def _with(**changes):
    obj = copy.deepcopy(BASE)
    obj.update(changes)
    return obj


def test_obstacle_ids_and_elbows_are_read_written_and_named_in_messages(tmp_path):
    obj = _with(start_elbow=-1, goal_elbow=-1)
    obj["obstacles"][0]["id"] = "column"
    scenario = parse_scenario(obj)
    assert scenario.obstacles[0].id == "column" and scenario.obstacles[1].id is None
    assert (scenario.start_elbow, scenario.goal_elbow, scenario.elbow) == (-1, -1, -1)
    dump_scenario(scenario, tmp_path / "s.json")
    assert load_scenario(tmp_path / "s.json") == scenario
    assert json.loads((tmp_path / "s.json").read_text())["obstacles"][0]["id"] == "column"
    blocked = _with(start=[0.30, 0.30])
    blocked["obstacles"][0]["id"] = "column"
    assert "inside obstacles[0] (column)" in error_of(parse_scenario, blocked)


@pytest.mark.parametrize(
    ("changes", "field", "text"),
    [
        ({"start_elbow": 0}, "start_elbow", "expected 1 or -1"),
        ({"goal_elbow": True}, "goal_elbow", "expected 1 or -1"),
        ({"goal_elbow": "1"}, "goal_elbow", "expected 1 or -1"),
        ({"start_elbow": 1, "goal_elbow": -1}, "goal_elbow", "one elbow branch"),
    ],
)
def test_bad_elbows(changes, field, text):
    message = error_of(parse_scenario, _with(**changes))
    assert message.startswith(f"{field}:") and text in message


@pytest.mark.parametrize(
    ("ident", "text"), [("", "non-empty"), (" a", "surrounding"), ("a:b", "':'"), (7, "string")]
)
def test_bad_obstacle_ids(ident, text):
    obj = _with()
    obj["obstacles"][1]["id"] = ident
    message = error_of(parse_scenario, obj)
    assert message.startswith("obstacles[1].id:") and text in message


def test_a_repeated_obstacle_id_is_refused():
    obj = _with()
    obj["obstacles"][0]["id"] = obj["obstacles"][2]["id"] = "post"
    assert error_of(parse_scenario, obj) == 'obstacles[2].id: "post" is already obstacles[0]'


def test_an_end_out_of_reach_on_its_elbow_is_refused():
    # On a map behind the base, theta1 = atan2(y, x) - beta leaves the joint-1 limit on one
    # branch only.
    obj = _with(
        map={"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]},
        obstacles=[],
        start=[-0.4924, 0.0868],  # radius 0.5 m, polar angle 170 deg
        goal=[0.3, 0.3],
    )
    arm = Scara()
    from scara.kinematics import reachable

    branch = [e for e in (1, -1) if not reachable(arm, obj["start"], elbow=e)]
    assert branch, "the test point must be reachable on one branch only"
    message = error_of(parse_scenario, {**obj, "start_elbow": branch[0]})
    assert message.startswith("start_elbow:") and "not reachable" in message


def test_a_repeated_key_among_thirty_thousand_is_named(tmp_path):
    """Duplicate keys are found by counting once (a count per key made this quadratic: 23 s)."""
    text = scenario_text()
    extra = ", ".join(f'"k{i}": {i}' for i in range(30_000))
    path = tmp_path / "many.json"
    path.write_text(text.rstrip()[:-1] + f', {extra}, "k17": 0}}\n')
    with pytest.raises(ScenarioError, match=r"^k17: key given more than once$"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("obstacle", "field"),
    [
        ({"type": "rectangle", "center": [1e154, 0.3], "size": [0.1, 0.1]}, "center[0]"),
        ({"type": "rectangle", "center": [0.4, 0.3], "size": [1e154, 0.1]}, "size[0]"),
        ({"type": "circle", "center": [0.4, 0.3], "radius": 1e154}, "radius"),
        ({"type": "polygon", "vertices": [[0.4, 0.3], [1e154, 0.3], [0.4, 0.5]]}, "vertices[1][0]"),
    ],
)
def test_version_2_shapes_past_any_cell_are_refused_naming_the_field(obstacle, field):
    """A version-2 shape of about 1e154 m overflowed the prism arithmetic (issue 21)."""
    root = Path(__file__).resolve().parents[2]
    obj = json.loads((root / "examples" / "scenarios" / "arm_column.json").read_text())
    obj["obstacles"] = [{**obstacle, "height": 0.3}]
    message = error_of(parse_scenario, obj)
    assert message.startswith(f"obstacles[0].{field}: must be within 1000 m"), message
