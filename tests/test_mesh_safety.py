"""Meshes are read only from the robot's own folders, and only when they are meshes (issue 21, 5).

A replay page embeds the mesh files byte for byte, so a URDF that names a file outside the
robot's package or folder (through ``..`` or a symbolic link), or a private file renamed to
``.stl``, must not end up in it. Each case is a URDF written into ``tmp_path``: the bundled
three-joint arm with its base drawn by the mesh under test.
"""

import os
import struct
from pathlib import Path

import pytest

from wbc.core.errors import WbcError
from wbc.model.robot import RobotModel, load_robot
from wbc.viz.mesh_files import MeshRefused, check_meshes, resolve_visual_mesh

ROBOTS = Path(__file__).resolve().parent.parent / "robots"
SECRET = "root:x:0:0:root:/root:/bin/bash\nprivate-line-that-must-stay-home\n"
STL = """solid tri
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 0.1 0 0
      vertex 0 0.1 0
    endloop
  endfacet
endsolid tri
"""
BASE_VISUAL = '<geometry><cylinder length="0.02" radius="0.06"/></geometry>'


def _binary_stl() -> bytes:
    triangle = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0)
    return b"binary mesh".ljust(80, b" ") + struct.pack("<I", 1) + triangle


def _arm(tmp_path: Path, filename: str) -> RobotModel:
    """The bundled three-joint arm in ``tmp_path/arm`` with its base mesh named ``filename``."""
    folder = tmp_path / "arm"
    folder.mkdir(exist_ok=True)
    urdf = (ROBOTS / "gierlak3dof.urdf").read_text()
    assert BASE_VISUAL in urdf
    urdf = urdf.replace(BASE_VISUAL, f'<geometry><mesh filename="{filename}"/></geometry>', 1)
    (folder / "arm.urdf").write_text(urdf)
    robot_yaml = (ROBOTS / "gierlak3dof.yaml").read_text()
    (folder / "arm.yaml").write_text(robot_yaml.replace("gierlak3dof.urdf", "arm.urdf"))
    return load_robot(str(folder / "arm.yaml"))


@pytest.fixture
def outside(tmp_path):
    """A folder beside the robot's holding a private file and a valid mesh."""
    folder = tmp_path / "outside"
    folder.mkdir()
    (folder / "passwd").write_text(SECRET)
    (folder / "real.stl").write_text(STL)
    return folder


def _refused(robot: RobotModel, cause: str) -> None:
    problems = check_meshes(robot)
    assert len(problems) == 1, problems
    assert "arm.yaml: link 'base': mesh" in problems[0] and cause in problems[0], problems[0]
    assert "\n" not in problems[0]


def test_a_small_ascii_stl_in_the_robot_folder_is_drawn(tmp_path):
    (tmp_path / "arm" / "meshes").mkdir(parents=True)
    (tmp_path / "arm" / "meshes" / "base.stl").write_text(STL)
    robot = _arm(tmp_path, "meshes/base.stl")
    assert check_meshes(robot) == []
    from wbc.viz.robot_visuals import visual_parts

    base = [p for p in visual_parts(robot, warn=None) if p.name == "base_0"]
    assert base[0].kind == "mesh" and base[0].mesh_path.name == "base.stl"


@pytest.mark.parametrize(
    "name, content",
    [("bin.stl", _binary_stl()), ("m.obj", b"# a triangle\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")],
)
def test_binary_stl_and_obj_meshes_are_accepted(tmp_path, name, content):
    (tmp_path / "arm").mkdir()
    (tmp_path / "arm" / name).write_bytes(content)
    assert check_meshes(_arm(tmp_path, name)) == []


def test_a_symbolic_link_that_leaves_the_folder_is_refused(tmp_path, outside):
    (tmp_path / "arm").mkdir()
    os.symlink(outside / "real.stl", tmp_path / "arm" / "base.stl")
    _refused(_arm(tmp_path, "base.stl"), "resolves outside the URDF's and the robot file's")


def test_a_relative_path_up_and_out_is_refused(tmp_path, outside):
    _refused(_arm(tmp_path, "../outside/real.stl"), "resolves outside")


def test_an_absolute_path_elsewhere_is_refused(tmp_path, outside):
    _refused(_arm(tmp_path, f"file://{outside / 'real.stl'}"), "resolves outside")


def test_a_package_path_is_confined_to_its_package(tmp_path, outside):
    # package_dirs of a URDF named by file is its folder: package://pkg/ is arm/pkg/
    (tmp_path / "arm" / "pkg").mkdir(parents=True)
    (tmp_path / "arm" / "stray.stl").write_text(STL)
    _refused(_arm(tmp_path, "package://pkg/../../outside/real.stl"), "leaves the folder of package")
    _refused(_arm(tmp_path, "package://pkg/../stray.stl"), "leaves the folder of package")
    _refused(_arm(tmp_path, "package://../outside/real.stl"), "is not package://PACKAGE/PATH")
    (tmp_path / "arm" / "pkg" / "ok.stl").write_text(STL)
    assert check_meshes(_arm(tmp_path, "package://pkg/ok.stl")) == []
    # the package folder itself may be a link (an installed share folder): its files are its own
    (tmp_path / "installed" / "pkg2").mkdir(parents=True)
    (tmp_path / "installed" / "pkg2" / "ok.stl").write_text(STL)
    os.symlink(tmp_path / "installed" / "pkg2", tmp_path / "arm" / "pkg2")
    assert check_meshes(_arm(tmp_path, "package://pkg2/ok.stl")) == []


def test_the_issue_reproduction_package_etc_passwd_is_refused(tmp_path):
    robot = _arm(tmp_path, "package://pkg/../../etc/passwd")
    _refused(robot, "mesh 'package://pkg/../../etc/passwd'")
    with pytest.raises(MeshRefused):
        resolve_visual_mesh("package://pkg/../../../../../../../../etc/passwd", "base",
                            robot.urdf_path, robot.package_dirs, robot.source)  # fmt: skip


@pytest.mark.parametrize("name", ["passwd.stl", "passwd.obj", "passwd.dae"])
def test_a_private_file_renamed_to_a_mesh_suffix_is_refused(tmp_path, name):
    (tmp_path / "arm").mkdir()
    (tmp_path / "arm" / name).write_text(SECRET)
    _refused(_arm(tmp_path, name), "refused: not a")


def test_a_binary_stl_size_with_a_text_body_is_refused(tmp_path):
    # 84 + 50 bytes of text: the size of a one-triangle binary STL, but no mesh
    (tmp_path / "arm").mkdir()
    text = ("x" * 80).encode() + struct.pack("<I", 1) + SECRET.encode()[:50].ljust(50, b"z")
    (tmp_path / "arm" / "fake.stl").write_bytes(text)
    _refused(_arm(tmp_path, "fake.stl"), "not an STL file")


def test_a_collada_texture_outside_the_folder_is_refused(tmp_path, outside):
    (tmp_path / "arm").mkdir()
    dae = _collada_triangle(f"<library_images><image id='t'><init_from>{outside / 'passwd'}"
                            "</init_from></image></library_images>")  # fmt: skip
    (tmp_path / "arm" / "tex.dae").write_text(dae)
    _refused(_arm(tmp_path, "tex.dae"), "texture")
    (tmp_path / "arm" / "plain.dae").write_text(_collada_triangle(""))
    assert check_meshes(_arm(tmp_path, "plain.dae")) == []


def test_a_missing_or_unsupported_mesh_is_one_line(tmp_path):
    _refused(_arm(tmp_path, "nowhere.stl"), "not found")
    (tmp_path / "arm" / "base.ply").write_text("ply\n")
    _refused(_arm(tmp_path, "base.ply"), "unsupported mesh format .ply")


def test_a_refused_mesh_is_left_out_of_the_replay_with_a_warning(tmp_path, capsys):
    (tmp_path / "arm").mkdir()
    (tmp_path / "arm" / "base.stl").write_text(SECRET)
    robot = _arm(tmp_path, "base.stl")
    from wbc.runs.scenario import load_scenario
    from wbc.viz.replay import replay_html
    from wbc.viz.scene import Scene

    scenario = load_scenario("gierlak2021_force_only", [f"robot={tmp_path / 'arm' / 'arm.yaml'}"])
    scene = Scene(robot, scenario.spec)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning: arm.yaml: link 'base': mesh 'base.stl'" in err
    assert "drawn without it" in err
    q = robot.q_home
    columns = {"t": [0.0, 0.1], **{f"q{k + 1}": [q[k], q[k]] for k in range(robot.nq)}}
    page, _ = replay_html(scene, columns)
    assert "private-line" not in page
    assert "base_0" not in "".join(scene._part_paths)


def test_check_meshes_of_the_bundled_robots_finds_nothing_and_imports_no_meshcat():
    import subprocess
    import sys

    code = (
        "import sys\nfrom wbc.model.robot import load_robot\n"
        "from wbc.viz.mesh_files import check_meshes\n"
        "for r in ('panda', 'ur5', 'gierlak3dof'):\n"
        "    assert check_meshes(load_robot(r)) == [], r\n"
        "assert 'meshcat' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_mesh_refused_is_a_wbc_error():
    assert issubclass(MeshRefused, WbcError)


def _collada_triangle(extra: str) -> str:
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  {extra}
  <library_geometries>
    <geometry id="g"><mesh>
      <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
        <technique_common><accessor source="#pa" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/>
          <param name="Z" type="float"/></accessor></technique_common></source>
      <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p>
      </triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def test_wbc_validate_calls_a_robot_with_a_refused_mesh_invalid(tmp_path, outside, capsys):
    from wbc.cli.main import main

    (tmp_path / "arm").mkdir()
    os.symlink(outside / "passwd", tmp_path / "arm" / "base.stl")
    _arm(tmp_path, "base.stl")
    assert main(["validate", str(tmp_path / "arm" / "arm.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "link 'base'" in err and "base.stl" in err
    assert len(err.strip().splitlines()) == 1 and "private-line" not in err
