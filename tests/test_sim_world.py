"""World files and spawn SDF: every bad input gives a clear error naming the file and the field."""
import pytest

from tb3_sim_bullet.errors import SimError, WorldError
from tb3_sim_bullet.sdf import parse_sdf
from tb3_sim_bullet.simulator import Simulator
from tb3_sim_bullet.world import load_world

GOOD = """
robot: {pose: {x: 0.5, y: -0.5, yaw_deg: 90}}
models:
  - name: room
    static: true
    shapes:
      - {type: box, size: [2.0, 0.1, 0.5], pos: [0.0, 1.0, 0.25]}
  - name: post
    pose: {x: 1.0, y: 1.0}
    shapes:
      - {name: pole, type: cylinder, radius: 0.1, length: 0.5, pos: [0.0, 0.0, 0.25]}
    motion: {type: rotate, center: [0.0, 0.0], rate: 1.0}
tracked:
  - {label: post, model: post}
"""


def write(tmp_path, text, name="my_world.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_a_user_world_loads_and_runs(tmp_path):
    w = load_world(write(tmp_path, GOOD))
    assert w.name == "my_world" and w.robot.x == 0.5 and w.robot.yaw == pytest.approx(1.5707963)
    assert w.tracked_obstacles() == [("post", "post", (0.0, 0.0))]
    with Simulator(w) as s:
        s.advance(30)
        pose, twist = s.get_model_state("post")
        assert twist[5] == 1.0 and pose[0] ** 2 + pose[1] ** 2 == pytest.approx(2.0)


@pytest.mark.parametrize("text,field,msg", [
    ("models: []\n", "robot", "missing"),
    ("robot: {pose: {x: 0}}\n", "models", "missing"),
    ("robot: {pose: {x: zero}}\nmodels: []\n", "robot.pose.x", "finite number"),
    ("robot: {pose: {x: 0}, model: waffle}\nmodels: []\n", "robot.model", "unknown robot model"),
    ("robot: {pose: {}}\nmodels: [{name: a, shapes: [{type: box, size: [1, 1], pos: [0, 0, 0]}]}]\n",
     "models[0].shapes[0].size", "list of 3 numbers"),
    ("robot: {pose: {}}\nmodels: [{name: a, shapes: [{type: cylinder, radius: -1, length: 1, pos: [0, 0, 0]}]}]\n",
     "models[0].shapes[0].radius", "> 0"),
    ("robot: {pose: {}}\nmodels: [{name: a, shapes: [{type: mesh, pos: [0, 0, 0]}]}]\n",
     "models[0].shapes[0].type", "unknown shape type"),
    ("robot: {pose: {}}\nmodels: [{name: a, colour: red}]\n", "models[0].colour", "unknown field"),
    ("robot: {pose: {}}\nmodels: [{name: a}, {name: a}]\n", "models[1].name", "duplicate name"),
    ("robot: {pose: {}}\nmodels: [{name: a, static: true, motion: {type: rotate, rate: 1}}]\n",
     "models[0].motion", "static model"),
    ("robot: {pose: {}}\nmodels: [{name: a, motion: {type: waypoints, period: 0.05, tolerance: 0.05, start: [0, 0],"
     " steps: [[0, 0, 1, 1]]}}]\n", "models[0].motion.period", "multiple of the 1/30 s tick"),
    ("robot: {pose: {}}\nmodels: [{name: a, motion: {type: waypoints, period: 0.1, tolerance: 0.05, start: [0, 0],"
     " steps: [[0, 0, 1]]}}]\n", "models[0].motion.steps[0]", "[dx, dy, target_x, target_y]"),
    ("robot: {pose: {}}\nmodels: [{name: a, motion: {type: spin}}]\n", "models[0].motion.type", "unknown motion"),
    ("robot: {pose: {}}\nmodels: []\ntracked: [{label: x, model: nope}]\n", "tracked[0].model", "no model named"),
    ("robot: {pose: {}}\nmodels: [{name: a, static: yes please}]\n", "models[0].static", "true or false"),
])
def test_world_errors_name_file_and_field(tmp_path, text, field, msg):
    path = write(tmp_path, text, "bad_world.yaml")
    with pytest.raises(WorldError) as e:
        load_world(path)
    assert str(e.value).startswith(f"bad_world.yaml: {field}: ") and msg in str(e.value)


def test_world_file_level_errors(tmp_path):
    with pytest.raises(WorldError, match=r"stage_9: no such world \(known: (\w+, )*stage_1, stage_2, stage_3, stage_4"):
        load_world("stage_9")
    with pytest.raises(WorldError, match="cannot read world file"):
        load_world(str(tmp_path / "missing.yaml"))
    with pytest.raises(WorldError, match="broken.yaml: not valid YAML"):
        load_world(write(tmp_path, "robot: [1, 2\n", "broken.yaml"))
    with pytest.raises(WorldError, match="empty.yaml: .*empty"):
        load_world(write(tmp_path, "", "empty.yaml"))
    assert issubclass(WorldError, ValueError)


def test_sdf_parsing():
    m = parse_sdf("<sdf version='1.6'><model name='m'><pose>1 2 0 0 0 0</pose><static>true</static>"
                  "<link name='l'><pose>0 0 0.5 0 0 0</pose><collision name='c'><pose>0.1 0 0 0 0 0</pose>"
                  "<geometry><sphere><radius>0.2</radius></sphere></geometry></collision></link></model></sdf>")
    assert m.name == "m" and m.static and m.pose[0:3] == (1.0, 2.0, 0.0)
    (s,) = m.shapes
    assert s.kind == "sphere" and s.collision and not s.visual and s.pos == pytest.approx((0.1, 0.0, 0.5))
    for xml, msg in [("", "empty"), ("<sdf><model name='a'>", "malformed SDF XML"),
                     ("<robot name='r'/>", "URDF"), ("<sdf><world name='w'/></sdf>", "<world>"),
                     ("<sdf><model name='a'/><model name='b'/></sdf>", "exactly one <model>"),
                     ("<sdf><model name='a'><include><uri>model://x</uri></include></model></sdf>", "<include>"),
                     ("<sdf><model name='a'><link name='l'><visual name='v'><geometry><plane/></geometry></visual>"
                      "</link></model></sdf>", "unknown geometry <plane>"),
                     ("<sdf><model name='a'><link name='l'><collision name='c'><geometry><box><size>1 1</size>"
                      "</box></geometry></collision></link></model></sdf>", "expected 3 numbers"),
                     ("<sdf><model name='a'><pose>1 2 x 0 0 0</pose></model></sdf>", "expected numbers")]:
        with pytest.raises(SimError, match=msg.replace("<", "<").replace("(", r"\(")):
            parse_sdf(xml)
