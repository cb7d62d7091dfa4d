"""Eight threads running `reduce` at once write the same bytes, and return the same reports,
as a serial run of the command line."""

import threading

import ratmotion
from conftest import FIXTURES


def test_eight_threads_reduce_to_the_bytes_of_a_serial_cli_run(cli, teapot, animated, tmp_path):
    inputs = [teapot, animated] * 4
    options = [["--tolerance", "1e-4"], ["--interpolation", "cubic"], ["--tolerance", "3e-4"],
               ["--rotations", "short"], ["--player", "blender"], ["--tolerance", "1e-5"],
               [], ["--interpolation", "cubic", "--tolerance", "2e-4"]]
    keywords = [{"tolerance": 1e-4}, {"interpolation": "cubic"}, {"tolerance": 3e-4},
                {"rotations": "short"}, {"player": "blender"}, {"tolerance": 1e-5},
                {}, {"interpolation": "cubic", "tolerance": 2e-4}]
    serial, threaded = tmp_path / "serial", tmp_path / "threads"
    serial.mkdir()
    threaded.mkdir()
    expected = []
    for k, (i, o) in enumerate(zip(inputs, options)):
        expected.append(cli.json(["reduce", i, "-o", serial / f"{k}.glb", *o]))
    results = [None] * 8
    errors = []
    barrier = threading.Barrier(8)

    def work(k):
        try:
            barrier.wait()
            results[k] = ratmotion.reduce(inputs[k], threaded / f"{k}.glb", **keywords[k])
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k in range(8):
        assert (threaded / f"{k}.glb").read_bytes() == (serial / f"{k}.glb").read_bytes(), k
        got, want = dict(results[k]), dict(expected[k])
        # The reports name the files written, which are in two folders.
        assert [s for _, s in got.pop("files")] == [s for _, s in want.pop("files")]
        assert got == want, k
