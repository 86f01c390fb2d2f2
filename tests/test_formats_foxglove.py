"""The Foxglove layout: a well-formed layout tree whose every topic and plotted field is in a real flight.mcap."""
from __future__ import annotations

import json

import pytest
from demo_run import flown_demo
from mcap.reader import make_reader

from soar.formats.foxglove import TEMPLATE, layout_for, write_layout

SCHEMA_OF_PANEL_TOPIC = {"map!fix": "foxglove.LocationFix", "3D!scene": ("foxglove.PoseInFrame",
                                                                       "foxglove.SceneUpdate")}


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    folder = flown_demo(tmp_path_factory)
    channels, first = {}, {}
    with open(folder / "flight.mcap", "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            channels[channel.topic] = schema.name
            first.setdefault(channel.topic, json.loads(message.data))
    return folder, channels, first


def leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert set(node) >= {"first", "second", "direction"} and node["direction"] in ("row", "column")
    assert 0 < node.get("splitPercentage", 50) < 100
    return leaves(node["first"]) + leaves(node["second"])


def test_layout_tree_and_panels_agree():
    layout = layout_for(["g1", "g2", "g3"])
    assert set(layout) >= {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"}
    shown = leaves(layout["layout"])
    tabs = [t["layout"] for v in layout["configById"].values() for t in v.get("tabs", [])]
    assert sorted(shown + tabs) == sorted(layout["configById"])
    assert {p.split("!")[0] for p in layout["configById"]} == {"3D", "map", "Plot", "Tab", "RosOut"}


def test_template_opens_as_is_for_a_one_glider_run():
    assert layout_for(["g1"]) == json.loads(TEMPLATE.read_text())


@pytest.mark.flight
def test_every_topic_and_plotted_field_is_in_the_recording(recording, tmp_path):
    _, channels, first = recording
    gliders = sorted({t.split("/")[2] for t in channels if t.startswith("/glider/")})
    assert gliders == ["g1", "g2"]
    layout = json.loads(write_layout(tmp_path / "layout.json", gliders).read_text())
    config = layout["configById"]
    for series in (p for key in ("Plot!height", "Plot!energy") for p in config[key]["paths"]):
        topic, field = series["value"].split(".", 1)
        assert channels[topic] in ("coopsoar.GliderState", "coopsoar.Energy") and field in first[topic]
    assert len(config["Plot!height"]["paths"]) == len(config["Plot!energy"]["paths"]) == len(gliders)
    assert sorted(config["map!fix"]["topicColors"]) == [f"/glider/{g}/fix" for g in gliders]
    assert all(channels[t] == "foxglove.LocationFix" for t in config["map!fix"]["topicColors"])
    assert all(channels[t] in SCHEMA_OF_PANEL_TOPIC["3D!scene"] for t in config["3D!scene"]["topics"])
    assert config["3D!scene"]["followTf"] == first["/glider/g1/tf"]["child_frame_id"]
    logs = [v["topicToRender"] for k, v in config.items() if k.startswith("RosOut!")]
    assert sorted(logs) == [f"/glider/{g}/events" for g in gliders]
    assert all(channels[t] == "foxglove.Log" for t in logs)
    colours = [p["color"] for p in config["Plot!height"]["paths"]]
    assert len(set(colours)) == len(gliders)


def test_no_gliders_is_an_error():
    with pytest.raises(ValueError):
        layout_for([])
