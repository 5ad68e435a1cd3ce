"""Bad scenario files, each with the text its error message must contain (the field it names).

``BAD_CASES`` are self-contained file texts. The image cases need files next to the scenario, so
``write_image_case(case_id, directory)`` writes them. Both are reused by the CLI's exit-code tests.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image

__all__ = ["BAD_CASES", "BASE", "IMAGE_CASES", "write_image_case", "write_image_cases"]

#: The contract's example scenario without its map image: valid, start and goal free.
BASE: dict[str, Any] = {
    "version": 1,
    "name": "example",
    "map": {"size": [0.60, 0.60], "resolution": 0.01, "origin": [0.0, 0.0]},
    "safety_margin": 0.04,
    "start": [0.15, 0.15],
    "goal": [0.42, 0.33],
    "obstacles": [
        {"type": "circle", "center": [0.30, 0.30], "radius": 0.04},
        {"type": "rectangle", "center": [0.45, 0.15], "size": [0.08, 0.05], "angle": 0.3},
        {"type": "polygon", "vertices": [[0.10, 0.40], [0.18, 0.42], [0.14, 0.50]]},
    ],
}

_DELETE = object()


class Raw:
    """A JSON token written as is (for numbers json.dumps cannot spell, such as 1e999)."""

    def __init__(self, text: str) -> None:
        self.text = text


def scenario_text(changes: dict[tuple[str | int, ...], Any] | None = None) -> str:
    """Return ``BASE`` as JSON text with ``changes``: key path -> new value (``_DELETE`` drops)."""
    obj = copy.deepcopy(BASE)
    raws: dict[str, str] = {}
    for keys, value in (changes or {}).items():
        parent: Any = obj
        for key in keys[:-1]:
            parent = parent[key]
        if value is _DELETE:
            del parent[keys[-1]]
        elif isinstance(value, Raw):
            marker = f"@raw{len(raws)}@"
            raws[f'"{marker}"'] = value.text
            parent[keys[-1]] = marker
        else:
            parent[keys[-1]] = value
    text = json.dumps(obj, indent=2)  # writes NaN and Infinity tokens, as some tools do
    for marker, raw in raws.items():
        text = text.replace(marker, raw)
    return text


def _case(
    case_id: str, changes: dict[tuple[str | int, ...], Any], expect: str
) -> tuple[str, str, str]:
    return (case_id, scenario_text(changes), expect)


_NAN = float("nan")
_INF = float("inf")
_BIG_MAP = {"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]}

#: (case id, file text, text the one-line error message must contain).
BAD_CASES: list[tuple[str, str, str]] = [
    # The file as a whole.
    ("empty_file", "", "empty file"),
    ("whitespace_only", " \n\t\n", "empty file"),
    ("malformed_json", '{"version": 1, "map": ', "malformed JSON"),
    ("trailing_comma", scenario_text()[:-2] + ",\n}", "malformed JSON"),
    ("trailing_garbage", scenario_text() + "\nx", "malformed JSON"),
    ("top_level_list", "[1, 2]", "scenario: expected a JSON object"),
    ("top_level_null", "null", "scenario: expected a JSON object"),
    ("top_level_number", "1", "scenario: expected a JSON object"),
    ("duplicate_key", scenario_text()[:-2] + ',\n  "safety_margin": 0.05\n}', "safety_margin:"),
    # Version.
    ("missing_version", scenario_text({("version",): _DELETE}), "version:"),
    ("version_3", scenario_text({("version",): 3}), "version:"),
    ("version_2_with_plane_points", scenario_text({("version",): 2}), "start:"),
    ("version_string", scenario_text({("version",): "1"}), "version:"),
    ("version_true", scenario_text({("version",): True}), "version:"),
    ("version_null", scenario_text({("version",): None}), "version:"),
    # Unknown and missing keys.
    _case("unknown_top_key", {("colour",): "red"}, "colour:"),
    _case("unknown_map_key", {("map", "units"): "m"}, "map.units:"),
    _case("unknown_circle_key", {("obstacles", 0, "angle"): 0.1}, "obstacles[0].angle:"),
    _case("unknown_polygon_key", {("obstacles", 2, "center"): [0, 0]}, "obstacles[2].center:"),
    _case("missing_map", {("map",): _DELETE}, "map:"),
    _case("missing_map_size", {("map", "size"): _DELETE}, "map.size:"),
    _case("missing_map_resolution", {("map", "resolution"): _DELETE}, "map.resolution:"),
    _case("missing_safety_margin", {("safety_margin",): _DELETE}, "safety_margin:"),
    _case("missing_start", {("start",): _DELETE}, "start:"),
    _case("missing_goal", {("goal",): _DELETE}, "goal:"),
    _case("missing_radius", {("obstacles", 0, "radius"): _DELETE}, "obstacles[0].radius:"),
    _case("missing_rect_size", {("obstacles", 1, "size"): _DELETE}, "obstacles[1].size:"),
    _case("missing_vertices", {("obstacles", 2, "vertices"): _DELETE}, "obstacles[2].vertices:"),
    _case("missing_obstacle_type", {("obstacles", 0, "type"): _DELETE}, "obstacles[0].type:"),
    # Wrong types.
    _case("map_not_object", {("map",): [0.6, 0.6]}, "map:"),
    _case("size_as_string", {("map", "size", 0): "0.6"}, "map.size[0]:"),
    _case("size_one_number", {("map", "size"): [0.6]}, "map.size:"),
    _case("size_three_numbers", {("map", "size"): [0.6, 0.6, 0.6]}, "map.size:"),
    _case("size_as_number", {("map", "size"): 0.6}, "map.size:"),
    _case("size_boolean", {("map", "size", 1): True}, "map.size[1]:"),
    _case("resolution_boolean", {("map", "resolution"): False}, "map.resolution:"),
    _case("origin_one_number", {("map", "origin"): [0.0]}, "map.origin:"),
    _case("margin_as_string", {("safety_margin",): "0.04"}, "safety_margin:"),
    _case("start_as_string", {("start",): "0.15, 0.15"}, "start:"),
    _case("start_three_numbers", {("start",): [0.15, 0.15, 0.0]}, "start:"),
    _case("start_as_object", {("start",): {"x": 0.15, "y": 0.15}}, "start:"),
    _case("goal_element_string", {("goal", 1): "0.33"}, "goal[1]:"),
    _case("name_not_string", {("name",): 7}, "name:"),
    _case("obstacles_not_list", {("obstacles",): {"type": "circle"}}, "obstacles:"),
    _case("obstacle_not_object", {("obstacles", 1): [0.45, 0.15]}, "obstacles[1]:"),
    _case("obstacle_type_not_string", {("obstacles", 0, "type"): 1}, "obstacles[0].type:"),
    _case("center_as_string", {("obstacles", 0, "center"): "0.3 0.3"}, "obstacles[0].center:"),
    _case("radius_as_string", {("obstacles", 0, "radius"): "0.04"}, "obstacles[0].radius:"),
    _case("angle_as_string", {("obstacles", 1, "angle"): "0.3"}, "obstacles[1].angle:"),
    _case("vertices_not_list", {("obstacles", 2, "vertices"): 3}, "obstacles[2].vertices:"),
    _case(
        "vertex_one_number", {("obstacles", 2, "vertices", 1): [0.18]}, "obstacles[2].vertices[1]:"
    ),
    _case("map_image_not_string", {("map_image",): 3}, "map_image:"),
    _case("map_image_empty", {("map_image",): ""}, "map_image:"),
    # null is never a value.
    _case("null_name", {("name",): None}, "name:"),
    _case("null_obstacles", {("obstacles",): None}, "obstacles:"),
    _case("null_origin", {("map", "origin"): None}, "map.origin:"),
    _case("null_angle", {("obstacles", 1, "angle"): None}, "obstacles[1].angle:"),
    _case("null_map_image", {("map_image",): None}, "map_image:"),
    _case("null_start_element", {("start", 0): None}, "start[0]:"),
    _case("null_obstacle", {("obstacles", 0): None}, "obstacles[0]:"),
    # Non-finite numbers.
    _case("nan_resolution", {("map", "resolution"): _NAN}, "map.resolution:"),
    _case("infinite_margin", {("safety_margin",): _INF}, "safety_margin:"),
    _case("minus_infinity_start", {("start", 0): -_INF}, "start[0]:"),
    _case("nan_angle", {("obstacles", 1, "angle"): _NAN}, "obstacles[1].angle:"),
    _case("overflowing_radius", {("obstacles", 0, "radius"): Raw("1e999")}, "obstacles[0].radius:"),
    _case("huge_integer_size", {("map", "size", 0): Raw("1" + "0" * 400)}, "map.size[0]:"),
    # Zero or negative sizes, radii, resolution, margin; whole cells.
    _case("zero_map_width", {("map", "size", 0): 0}, "map.size[0]:"),
    _case("negative_map_height", {("map", "size", 1): -0.6}, "map.size[1]:"),
    _case("zero_resolution", {("map", "resolution"): 0.0}, "map.resolution:"),
    _case("negative_resolution", {("map", "resolution"): -0.01}, "map.resolution:"),
    _case("zero_margin", {("safety_margin",): 0}, "safety_margin:"),
    _case("negative_margin", {("safety_margin",): -0.04}, "safety_margin:"),
    _case("zero_radius", {("obstacles", 0, "radius"): 0.0}, "obstacles[0].radius:"),
    _case("negative_radius", {("obstacles", 0, "radius"): -0.1}, "obstacles[0].radius:"),
    _case("zero_rect_width", {("obstacles", 1, "size", 0): 0}, "obstacles[1].size[0]:"),
    _case("negative_rect_height", {("obstacles", 1, "size", 1): -0.05}, "obstacles[1].size[1]:"),
    _case("size_not_whole_cells", {("map", "size", 0): 0.605}, "map.size[0]:"),
    _case("resolution_not_dividing", {("map", "resolution"): 0.07}, "map.size[0]:"),
    _case("map_smaller_than_a_cell", {("map", "resolution"): 0.9}, "map.size[0]:"),
    # Limits: cells per map (a 1e-4 m grid on 0.6 m: 36 million), and a count past any float.
    _case("map_too_many_cells", {("map", "resolution"): 1e-4}, "map.resolution:"),
    _case(
        "map_cells_overflow",
        {("map", "resolution"): 1e-320},  # 0.6 m / 1e-320 m overflows to inf cells
        "map.resolution:",
    ),
    # Lengths and coordinates past any cell (1e154 m squared overflows a float).
    _case(
        "huge_radius", {("obstacles", 0, "radius"): 1e154}, "obstacles[0].radius: must be within"
    ),
    _case("huge_center", {("obstacles", 0, "center", 0): -1e154}, "obstacles[0].center[0]:"),
    _case("huge_rect", {("obstacles", 1, "size", 1): 1e154}, "obstacles[1].size[1]:"),
    _case(
        "huge_vertex", {("obstacles", 2, "vertices", 1, 0): 1e154}, "obstacles[2].vertices[1][0]:"
    ),
    _case("huge_origin", {("map", "origin", 1): 2e3}, "map.origin[1]:"),
    # Lengths below a nanometre (1e-300 m: the squared edge underflowed, numpy warned).
    _case(
        "tiny_rect", {("obstacles", 1, "size", 0): 1e-300}, "obstacles[1].size[0]: must be at least"
    ),
    _case("tiny_margin", {("safety_margin",): 1e-12}, "safety_margin: must be at least 1e-09 m"),
    # At most 10 000 obstacles (a denser scene is a map image).
    _case(
        "too_many_obstacles",
        {("obstacles",): [{"type": "circle", "center": [0.5, 0.5], "radius": 0.001}] * 10_001},
        "obstacles: 10,001 obstacles, over the limit of 10,000",
    ),
    # Version 2's keys, points and heights in a version-1 file: say it may need "version": 2.
    _case("v2_key_in_v1", {("payload_kg",): 1.0}, "payload_kg: unknown key in version 1"),
    _case("v2_point_in_v1", {("start",): [0.15, 0.15, 0.1]}, "start: expected [x, y] in version 1"),
    _case(
        "v2_height_in_v1",
        {("obstacles", 0, "height"): 0.1},
        "obstacles[0].height: unknown key in version 1 (a version-2 key: the whole arm in 3-D "
        'needs "version": 2)',
    ),
    # Text no UTF-8 output can hold: a lone surrogate escape (valid JSON).
    _case("lone_surrogate_id", {("obstacles", 0, "id"): "b\ud800d"}, "obstacles[0].id:"),
    _case("lone_surrogate_name", {("name",): "x\udc80"}, "name:"),
    # Polygons.
    _case(
        "polygon_two_vertices",
        {("obstacles", 2, "vertices"): [[0.1, 0.4], [0.2, 0.4]]},
        "obstacles[2].vertices:",
    ),
    _case("polygon_no_vertices", {("obstacles", 2, "vertices"): []}, "obstacles[2].vertices:"),
    # A vertex that folds back 1e-11 m off its edge: shapely calls it valid, the prisms did not
    # (version 2 crashed); one rule for both versions.
    _case(
        "polygon_spike",
        {
            ("obstacles", 2, "vertices"): [
                [0.30, 0.40],
                [0.40, 0.40],
                [0.40, 0.50],
                [0.35, 0.50],
                [0.45, 0.50 + 1e-11],
                [0.30, 0.50],
            ]
        },
        "obstacles[2].vertices[3]: (0.35, 0.5) is the tip of a zero-width spike",
    ),
    _case(
        "polygon_collinear",
        {("obstacles", 2, "vertices"): [[0.1, 0.4], [0.15, 0.45], [0.2, 0.5]]},
        "obstacles[2].vertices:",
    ),
    _case(
        "polygon_bowtie",
        {("obstacles", 2, "vertices"): [[0.1, 0.4], [0.2, 0.5], [0.2, 0.4], [0.1, 0.5]]},
        "obstacles[2].vertices:",
    ),
    _case(
        "polygon_repeated_vertex",
        {("obstacles", 2, "vertices"): [[0.1, 0.4], [0.18, 0.42], [0.18, 0.42], [0.14, 0.5]]},
        "obstacles[2].vertices[2]:",
    ),
    _case(
        "polygon_closed_ring",
        {("obstacles", 2, "vertices"): [[0.1, 0.4], [0.18, 0.42], [0.14, 0.5], [0.1, 0.4]]},
        "obstacles[2].vertices[3]:",
    ),
    _case("unknown_obstacle_type", {("obstacles", 0, "type"): "sphere"}, "obstacles[0].type:"),
    _case("obstacle_type_capitalised", {("obstacles", 0, "type"): "Circle"}, "obstacles[0].type:"),
    # Start and goal not free.
    _case("start_in_circle_margin", {("start",): [0.3, 0.37]}, "start:"),
    _case("start_inside_circle", {("start",): [0.3, 0.3]}, "start:"),
    _case("goal_in_rectangle_margin", {("goal",): [0.45, 0.21]}, "goal:"),
    _case("goal_inside_polygon", {("goal",): [0.14, 0.44]}, "goal:"),
    _case("start_outside_map", {("start",): [0.61, 0.3]}, "start:"),
    _case("goal_outside_map_below", {("goal",): [0.4, -0.01]}, "goal:"),
    _case("start_inside_inner_reach", {("start",): [0.05, 0.05]}, "start:"),
    _case("goal_beyond_reach", {("map",): _BIG_MAP, ("goal",): [0.5, 0.5]}, "goal:"),
    _case("start_beyond_joint_limits", {("map",): _BIG_MAP, ("start",): [-0.6, -0.01]}, "start:"),
    _case("start_equal_to_goal", {("start",): [0.42, 0.33]}, "goal:"),
]

#: (case id, text the error message must contain) for :func:`write_image_case`.
IMAGE_CASES: list[tuple[str, str]] = [
    ("image_missing", "map_image:"),
    ("image_garbage", "map_image:"),
    ("image_truncated", "map_image:"),
    ("image_is_directory", "map_image:"),
    ("image_not_png", "map_image:"),
    ("image_wrong_shape", "map_image:"),
    ("image_transposed", "map_image:"),
    ("start_near_dark_pixel", "start:"),
    ("goal_on_dark_pixel_16bit", "goal:"),
]


def _white(rows: int = 60, cols: int = 60) -> NDArray[np.uint8]:
    return np.full((rows, cols), 255, dtype=np.uint8)


def write_image_case(case_id: str, directory: Path) -> Path:
    """Write the scenario of image case ``case_id`` and its files into ``directory``.

    Returns the scenario file's path; its ``map_image`` is relative to ``directory``.
    """
    directory.mkdir(parents=True, exist_ok=True)
    changes: dict[tuple[str | int, ...], Any] = {("map_image",): "map.png"}
    image = directory / "map.png"
    if case_id == "image_missing":
        changes[("map_image",)] = "no/such/map.png"
    elif case_id == "image_garbage":
        image.write_bytes(b"this is not a PNG file\n")
    elif case_id == "image_truncated":
        Image.fromarray(np.random.default_rng(5).integers(0, 256, (60, 60), dtype=np.uint8)).save(
            image
        )
        image.write_bytes(image.read_bytes()[:200])
    elif case_id == "image_is_directory":
        image.mkdir(exist_ok=True)
    elif case_id == "image_not_png":
        changes[("map_image",)] = "map.jpg"
        Image.fromarray(_white()).save(directory / "map.jpg", format="JPEG")
    elif case_id == "image_wrong_shape":
        Image.fromarray(_white(20, 10)).save(image)
    elif case_id == "image_transposed":
        changes[("map", "size")] = [0.6, 0.3]  # 30 rows, 60 columns
        changes[("obstacles",)] = []
        changes[("goal",)] = [0.42, 0.25]
        Image.fromarray(_white(60, 30)).save(image)
    elif case_id == "start_near_dark_pixel":
        pixels = _white()
        pixels[59 - 16, 15] = 0  # the cell [0.15, 0.16] x [0.16, 0.17], 1 cm above start
        Image.fromarray(pixels).save(image)
    elif case_id == "goal_on_dark_pixel_16bit":
        pixels16 = np.full((60, 60), 65535, dtype=np.uint16)
        pixels16[59 - 33, 42] = 32767  # the cell [0.42, 0.43] x [0.33, 0.34]; goal at its corner
        Image.fromarray(pixels16).save(image)
    else:
        raise KeyError(case_id)
    path = directory / "scenario.json"
    path.write_text(scenario_text(changes), encoding="utf-8")
    return path


def write_image_cases(directory: Path) -> list[tuple[str, Path, str]]:
    """Write every image case into its own subdirectory: ``(case id, scenario path, expect)``."""
    return [(cid, write_image_case(cid, directory / cid), expect) for cid, expect in IMAGE_CASES]
