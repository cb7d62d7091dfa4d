"""The Python functions against the command line run as a process on the same files: the same
reports (the dicts --json prints), the same bytes, the same messages and exit codes."""

import json
import threading
import time

import numpy as np
import pytest

import ratmotion
from conftest import BAD, FIXTURES

FIG5 = FIXTURES / "paper" / "fig5.json"
TEAPOT = FIXTURES / "teapot.obj"


def test_bake_returns_the_clis_json_and_writes_the_same_bytes(cli, tmp_path):
    out = tmp_path / "t.gltf"
    args = ["bake", TEAPOT, "--motion", FIG5, "-o", out, "--tolerance", "1e-3",
            "--player", "blender", "--rotations", "short", "--embed"]
    expected = cli.json(args)
    cli_bytes = out.read_bytes()
    out.unlink()
    got = ratmotion.bake(TEAPOT, str(out), motion=FIG5, tolerance=1e-3, player="blender",
                         rotations="short", embed=True)
    assert got == expected
    assert out.read_bytes() == cli_bytes


def test_reduce_returns_the_clis_json_and_writes_the_same_bytes(cli, teapot, tmp_path):
    out = tmp_path / "r.glb"
    expected = cli.json(["reduce", teapot, "-o", out, "--tolerance", "1e-4", "--interpolation", "cubic"])
    cli_bytes = out.read_bytes()
    out.unlink()
    got = ratmotion.reduce(str(teapot), out, tolerance=1e-4, interpolation="cubic")
    assert got == expected
    assert out.read_bytes() == cli_bytes
    assert got["animations"][0]["keys_after"] < got["animations"][0]["keys_before"]


def test_reduce_of_named_animations_repeats_the_flag(cli, animated, tmp_path):
    out = tmp_path / "r.glb"
    args = ["reduce", animated, "-o", out, "--animation", "hierarchy_targets", "--animation", "Slide"]
    expected = cli.json(args)
    assert ratmotion.reduce(animated, out, animation=["hierarchy_targets", "Slide"]) == expected


def test_verify_and_verify_against_return_the_clis_json(cli, animated, tmp_path):
    spec = FIXTURES / "hierarchy_targets.json"
    mesh = FIXTURES / "hierarchy.glb"
    expected = cli.json(["verify", animated, "--motion", spec, "--input", mesh])
    assert ratmotion.verify(animated, motion=spec, input=mesh) == expected
    assert expected["outcome"] == "within"
    reduced = tmp_path / "r.glb"
    ratmotion.reduce(animated, reduced, tolerance=1e-4)
    expected = cli.json(["verify", reduced, "--against", animated, "--tolerance", "1e-4"])
    assert ratmotion.verify_against(reduced, animated, tolerance=1e-4) == expected


def test_fit_and_info_return_the_clis_json(cli, animated, tmp_path):
    out = tmp_path / "arm.json"
    expected = cli.json(["fit", animated, "--node", "Arm", "-o", out, "--degree", "3"])
    cli_spec = out.read_bytes()
    out.unlink()
    assert ratmotion.fit(animated, out, node="Arm", degree=3) == expected
    assert out.read_bytes() == cli_spec
    assert ratmotion.info(animated) == cli.json(["info", animated])


def test_trajectory_returns_the_document_the_cli_writes(cli, tmp_path):
    out = tmp_path / "t.json"
    cli.ok(["trajectory", "--motion", FIG5, "--point", "1", "-2", "0.5", "--point", "0", "0", "1", "-o", out])
    expected = json.loads(out.read_text())
    assert ratmotion.trajectory(FIG5, point=[[1, -2, 0.5], [0, 0, 1]]) == expected
    # One point as [x, y, z], and numpy input.
    one = ratmotion.trajectory(FIG5, point=np.array([1.0, -2.0, 0.5]))
    assert one["motions"] == expected["motions"]
    written = tmp_path / "w.json"
    assert ratmotion.trajectory(motion=FIG5, point=[1, -2, 0.5], output=written)["point"] == [1.0, -2.0, 0.5]
    assert written.is_file()


def test_frames_gives_numpy_arrays_of_the_clis_frames(cli, tmp_path):
    out = tmp_path / "f.json"
    cli.ok(["frames", "--motion", FIG5, "--fps", "30", "-o", out])
    doc = json.loads(out.read_text())
    got = ratmotion.frames(FIG5, fps=30)
    assert got["fps"] == 30.0
    m, frames = got["motions"][0], doc["motions"][0]["frames"]
    assert m["name"] == "fig5" and m["target"] is None
    assert m["times"].shape == (91,) and m["translations"].shape == (91, 3)
    assert m["quaternions"].shape == (91, 4) and m["matrices"].shape == (91, 4, 4)
    np.testing.assert_array_equal(m["times"], [f["time"] for f in frames])
    np.testing.assert_array_equal(m["translations"], [f["translation"] for f in frames])
    np.testing.assert_array_equal(m["quaternions"], [f["rotation"] for f in frames])
    # The matrices, indexed [frame, row, column], move a point as the quaternion and the
    # translation do (rotation by q = (x, y, z, w): p + 2w (v x p) + 2 v x (v x p)).
    p = np.array([1.0, -2.0, 0.5])
    v, w = m["quaternions"][:, :3], m["quaternions"][:, 3:]
    vp = np.cross(v, p)
    by_quaternion = p + 2 * w * vp + 2 * np.cross(v, vp) + m["translations"]
    by_matrix = m["matrices"][:, :3, :3] @ p + m["matrices"][:, :3, 3]
    np.testing.assert_allclose(by_matrix, by_quaternion, atol=1e-12)
    np.testing.assert_array_equal(m["matrices"][:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (91, 1)))
    # With an output, the command's file is written too.
    csv = tmp_path / "f.csv"
    ratmotion.frames(FIG5, fps=30, output=csv)
    assert csv.read_text().startswith("motion,time,tx,ty,tz,qx,qy,qz,qw")


def test_bad_input_raises_with_the_clis_message(cli, tmp_path):
    missing = tmp_path / "missing.glb"
    out = tmp_path / "o.glb"
    with pytest.raises(ratmotion.BadInputError) as e:
        ratmotion.reduce(missing, out)
    assert str(e.value) == cli.error(["reduce", missing, "-o", out])
    assert e.value.exit_code == 2 and isinstance(e.value, ratmotion.Error)
    assert not isinstance(e.value, ratmotion.UsageError)
    for spec in ["nan.json", "zero_weight.json", "unknown_field.json"]:
        with pytest.raises(ratmotion.BadInputError) as e:
            ratmotion.bake(TEAPOT, out, motion=BAD / spec)
        assert str(e.value) == cli.error(["bake", TEAPOT, "--motion", BAD / spec, "-o", out])
    with pytest.raises(ratmotion.BadInputError) as e:
        ratmotion.info(BAD / "truncated.glb")
    assert str(e.value) == cli.error(["info", BAD / "truncated.glb"])
    assert not out.exists()


def test_bad_arguments_raise_usage_error_with_clap_s_message(cli, teapot, tmp_path):
    out = tmp_path / "o.glb"
    with pytest.raises(ratmotion.UsageError) as e:
        ratmotion.reduce(teapot, out, tolerence=1e-4)
    assert str(e.value) == cli.error(["reduce", teapot, "-o", out, "--tolerence", "1e-4"])
    assert "unexpected argument '--tolerence'" in str(e.value)
    with pytest.raises(ratmotion.UsageError) as e:
        ratmotion.reduce(teapot, out, tolerance=-1)
    assert str(e.value) == cli.error(["reduce", teapot, "-o", out, "--tolerance", "-1"])
    with pytest.raises(ratmotion.UsageError) as e:
        ratmotion.reduce(teapot, out, tolerance=float("nan"))
    assert str(e.value) == cli.error(["reduce", teapot, "-o", out, "--tolerance", "nan"])
    with pytest.raises(ratmotion.UsageError) as e:
        ratmotion.bake(TEAPOT, out)  # no motion
    assert str(e.value) == cli.error(["bake", TEAPOT, "-o", out])
    with pytest.raises(ratmotion.UsageError) as e:
        ratmotion.reduce(teapot, out, interpolation="cubic", player="blender")
    assert str(e.value) == cli.error(["reduce", teapot, "-o", out, "--interpolation", "cubic", "--player", "blender"])
    assert isinstance(e.value, ratmotion.BadInputError) and e.value.exit_code == 2
    assert not out.exists()


def test_a_verification_beyond_the_tolerance_raises_with_its_report(cli, animated):
    spec = FIXTURES / "hierarchy_targets.json"
    mesh = FIXTURES / "hierarchy.glb"
    args = ["verify", animated, "--motion", spec, "--input", mesh, "--tolerance", "1e-12"]
    p = cli.run([*args, "--json"])
    assert p.returncode == 1
    text = cli.run(args)
    with pytest.raises(ratmotion.VerificationError) as e:
        ratmotion.verify(animated, motion=spec, input=mesh, tolerance=1e-12)
    assert e.value.summary == json.loads(p.stdout)
    assert e.value.exit_code == 1
    assert str(e.value) == text.stdout.rstrip().splitlines()[-1]
    assert isinstance(e.value, ratmotion.NotProvenError) == (e.value.summary["outcome"] == "unproven")


def test_the_gil_is_released_while_a_command_runs(teapot, tmp_path):
    done = threading.Event()
    result = {}

    def work():
        start = time.perf_counter()
        result["summary"] = ratmotion.reduce(teapot, tmp_path / "r.glb", tolerance=1e-6, player="blender")
        result["seconds"] = time.perf_counter() - start
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    t.start()
    # Wait until the call is inside Rust, then count how often this thread runs meanwhile.
    time.sleep(0.01)
    while not done.is_set():
        ticks += 1
        time.sleep(0.0005)
    t.join()
    assert result["summary"]["animations"]
    # Holding the GIL for the whole call would leave this thread no tick at all; with it
    # released, the loop runs at about a tick per millisecond.
    assert result["seconds"] > 0.05, "the call is long enough to tell"
    assert ticks >= 0.2 * result["seconds"] / 0.001, (ticks, result["seconds"])
