"""The bindings give what the command line gives, and bad input raises named errors."""

import csv
import json

import numpy as np
import pytest

import twin

ROOT_SCENES = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenes"


def _value(text):
    """A table1.csv cell as the bindings type it."""
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def test_render_gives_the_cli_frame_and_truth(tmp_path, cli):
    from PIL import Image

    out = tmp_path / "f.png"
    cli("render", "--zone", 1, "--seed", 3, "--out", out)
    frame, truth = twin.render(twin.Scene.load(), 1, 3)
    assert frame.dtype == np.uint8 and frame.shape == (480, 640)
    # Decoded by Pillow, not by the twin's own reader.
    assert np.array_equal(frame, np.asarray(Image.open(out)))
    assert frame.tobytes() == np.asarray(Image.open(out)).tobytes()
    assert truth == json.loads((tmp_path / "f.json").read_text())
    assert np.array_equal(twin.load_frame(out), frame)


def test_render_light_gain_and_zone_2(tmp_path, cli):
    from PIL import Image

    out = tmp_path / "z2.png"
    cli("render", "--zone", 2, "--seed", 5, "--light-gain", 0.8, "--out", out)
    frame, truth = twin.render(twin.Scene.load(), 2, 5, light_gain=0.8)
    assert np.array_equal(frame, np.asarray(Image.open(out)))
    assert truth == json.loads((tmp_path / "z2.json").read_text())


def test_recognize_gives_the_cli_report(tmp_path, cli):
    out = tmp_path / "f.png"
    cli("render", "--zone", 1, "--seed", 2, "--out", out)
    p = cli("recognize", "--json", "--scene", ROOT_SCENES / "cell.toml", out)
    expected = json.loads(p.stdout)
    got = twin.recognize(twin.load_frame(out), twin.Scene.load(), 1)
    for d in (expected, got):
        d.pop("timing_us", None)
        d.pop("timing", None)
    assert got == expected
    assert len(got["pieces"]) >= 1


def test_run_rows_and_files_are_the_cli_batch(tmp_path, cli):
    cli("run", "--cycles", 6, "--seed", 1, "--out", tmp_path / "cli")
    batch = twin.run(cycles=6)
    with open(tmp_path / "cli" / "table1.csv", newline="") as f:
        expected = [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(f)]
    assert len(batch) == 6
    assert batch.rows == expected
    assert batch.csv() == (tmp_path / "cli" / "table1.csv").read_text()
    assert "summary" in batch.summary and "validation" in batch.summary
    batch.write(tmp_path / "py")
    for name in ("table1.csv", "table1.json", "report.html", "manifest.json",
                 "fig20.svg" if (tmp_path / "cli" / "fig20.svg").exists() else "table1.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    cli_frames = sorted(p.name for p in (tmp_path / "cli" / "frames").iterdir())
    py_frames = sorted(p.name for p in (tmp_path / "py" / "frames").iterdir())
    assert cli_frames == py_frames
    df = batch.to_pandas()
    assert list(df.columns) == list(expected[0].keys()) and len(df) == 6


@pytest.mark.parametrize("source", ["drawn", "render"])
def test_dataset_x_is_the_cli_csv(tmp_path, cli, source):
    n = 24
    cli("dataset", "--patterns", n, "--seed", 4, "--source", source, "--format", "csv",
        "--jobs", 1, "--out", tmp_path / "d")
    x, y = twin.dataset(n, seed=4, source=source)
    with open(tmp_path / "d" / "patterns.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    expected = np.array([[np.float32(v) for v in r[:-1]] for r in body], dtype=np.float32)
    assert x.dtype == np.float32 and x.shape == (len(body), len(header) - 1)
    # 184 CFD&POSE features (the CSV has 185 columns with the label).
    assert x.shape[1] == 184
    assert x.tobytes() == expected.tobytes()
    assert y == [r[-1] for r in body]


def test_dataset_frames_come_back_when_asked():
    x, y, frames, truths = twin.dataset(6, seed=2, source="drawn", frames=True)
    assert len(frames) == len(truths) >= 1
    assert frames[0].dtype == np.uint8 and frames[0].shape == (480, 640)
    assert isinstance(truths[0], dict)


def test_fuzzy_artmap_round_trip_is_the_cli_model(tmp_path, cli):
    n = 60
    cli("dataset", "--patterns", n, "--seed", 7, "--source", "drawn", "--format", "csv",
        "--jobs", 1, "--out", tmp_path / "d")
    cli("train", tmp_path / "d" / "patterns.csv", "--out", tmp_path / "cli.json",
        "--vigilance", 0, "--seed", 1)
    x, y = twin.dataset(n, seed=7, source="drawn")
    net = twin.FuzzyArtmap(vigilance=0).fit(x, y)
    net.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    loaded = twin.FuzzyArtmap.load(tmp_path / "cli.json")
    assert loaded.predict(x) == net.predict(x)
    assert loaded.categories == net.categories >= 1
    accuracy = np.mean([p == t for p, t in zip(net.predict(x), y)])
    assert accuracy > 0.9
    cli_classify = cli("classify", tmp_path / "d" / "patterns.csv", "--model", tmp_path / "py.json")
    assert f"{100 * accuracy:.3f}%" in cli_classify.stdout


def test_bad_scenes_raise_scene_error(tmp_path):
    with pytest.raises(twin.SceneError, match="cannot read the file"):
        twin.Scene.load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("this is [ not toml")
    with pytest.raises(twin.SceneError):
        twin.Scene.load(bad)
    wrong = tmp_path / "wrong.toml"
    wrong.write_bytes(b"\xff\xfe\x00 binary")
    with pytest.raises(twin.SceneError):
        twin.Scene.load(wrong)
    assert issubclass(twin.SceneError, twin.TwinError)


@pytest.mark.parametrize(
    "frame",
    [
        np.zeros((480, 640), dtype=np.float64),
        np.zeros((480, 640), dtype=np.uint16),
        np.zeros((480, 640, 3), dtype=np.uint8),
        np.zeros((640,), dtype=np.uint8),
        np.zeros((480, 1280), dtype=np.uint8)[:, ::2],
        np.zeros((0, 640), dtype=np.uint8),
        [[0, 1], [2, 3]],
        "frame.png",
        None,
    ],
    ids=["float64", "uint16", "rgb", "1-d", "non-contiguous", "empty", "list", "str", "none"],
)
def test_bad_frames_raise_frame_error(frame):
    with pytest.raises(twin.FrameError):
        twin.recognize(frame)


def test_a_fortran_frame_is_refused_not_misread():
    with pytest.raises(twin.FrameError, match="C-contiguous"):
        twin.recognize(np.asfortranarray(np.zeros((480, 640), dtype=np.uint8)))


def test_bad_render_arguments_raise_render_error():
    scene = twin.Scene.load()
    with pytest.raises(twin.RenderError):
        twin.render(scene, 3, 1)
    with pytest.raises(twin.RenderError):
        twin.render(scene, 1, 1, light_gain=-1.0)
    with pytest.raises(twin.RenderError):
        twin.render(scene, 1, 1, light_gain=float("nan"))


def test_bad_patterns_raise_pattern_error(tmp_path):
    x = np.full((4, 3), 0.5, dtype=np.float32)
    y = ["a", "b", "a", "b"]
    net = twin.FuzzyArtmap()
    with pytest.raises(twin.ModelError):
        net.predict(x)
    with pytest.raises(twin.PatternError):
        net.fit(x.astype(np.float64), y)
    with pytest.raises(twin.PatternError):
        net.fit(x[:, ::2], y)
    with pytest.raises(twin.PatternError):
        net.fit(x, y[:3])
    with pytest.raises(twin.PatternError):
        net.fit(np.full((4, 3), 2.0, dtype=np.float32), y)
    with pytest.raises(twin.PatternError):
        net.fit(np.full((4, 3), np.nan, dtype=np.float32), y)
    with pytest.raises(twin.PatternError):
        twin.FuzzyArtmap(vigilance=2.0)
    net.fit(x, y)
    with pytest.raises(twin.PatternError):
        net.predict(np.full((2, 5), 0.5, dtype=np.float32))
    bad = tmp_path / "bad.json"
    bad.write_text('{"not": "a model"}')
    with pytest.raises(twin.ModelError):
        twin.FuzzyArtmap.load(bad)
    with pytest.raises(twin.ModelError):
        twin.FuzzyArtmap.load(tmp_path / "missing.json")


def test_bad_run_and_dataset_arguments_raise():
    with pytest.raises(twin.RunError):
        twin.run(cycles=0)
    with pytest.raises(twin.RunError):
        twin.run(cycles=2, protocol="chapter:2")
    with pytest.raises(twin.RunError):
        twin.run(protocol="no-such-generator:3")
    with pytest.raises(twin.DatasetError):
        twin.dataset(10, source="photographs")
    with pytest.raises(twin.DatasetError):
        twin.dataset(0)


def test_fortran_patterns_are_refused_not_misread():
    x = np.asfortranarray(np.full((4, 3), 0.5, dtype=np.float32))
    with pytest.raises(twin.PatternError, match="C-contiguous"):
        twin.FuzzyArtmap().fit(x, ["a", "b", "a", "b"])


def test_ctrl_c_interrupts_a_long_batch():
    import signal
    import subprocess
    import sys
    import time

    code = "import twin, sys; print('go', flush=True); twin.run(cycles=500)"
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "go"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert time.monotonic() - sent < 10
    assert "KeyboardInterrupt" in err and p.returncode != 0
