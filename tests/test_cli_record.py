"""Where `seriate record` and `seriate demo` write (--out): checked before the demonstration."""

import os

import pytest

from seriate.cli import main
from seriate.errors import DataFileError
from seriate.outpath import output_file, output_folder
from seriate.vision.stream import load_stream


def test_output_file_names(tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "notes.txt").write_text("not a folder\n")
    (tmp_path / "x.npz").mkdir()
    name = lambda out: output_file(out, "features.npz", ".npz", "feature stream")  # noqa: E731
    assert name(tmp_path / "d") == tmp_path / "d" / "features.npz"  # into the folder, not d.npz
    assert name(f"{tmp_path}/new/") == tmp_path / "new" / "features.npz"
    assert name(tmp_path / "new" / "s") == tmp_path / "new" / "s.npz"
    assert name(tmp_path / "s.npz") == tmp_path / "s.npz"
    assert name(tmp_path / "notes.txt") == tmp_path / "notes.txt.npz"
    with pytest.raises(DataFileError, match="notes.txt' is a file, not a folder"):
        name(tmp_path / "notes.txt" / "s.npz")
    with pytest.raises(DataFileError, match="it is a folder"):
        name(tmp_path / "x")  # x.npz is a folder
    assert output_folder(tmp_path / "d", "run folder") == tmp_path / "d"
    assert output_folder(tmp_path / "d" / "e" / "f", "run folder") == tmp_path / "d" / "e" / "f"
    with pytest.raises(DataFileError, match="is an existing file, not a run folder"):
        output_folder(tmp_path / "notes.txt", "run folder")
    with pytest.raises(DataFileError, match="notes.txt' is a file, not a folder"):
        output_folder(tmp_path / "notes.txt" / "run", "run folder")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    with pytest.raises(DataFileError, match="is not writable"):
        output_folder(ro / "run", "run folder")
    with pytest.raises(DataFileError, match="is not writable"):
        output_folder(ro, "run folder")


def test_bad_out_is_refused_before_the_demonstration(tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("not a folder\n")
    for cmd, out, needle in (("record", notes / "s.npz", "notes.txt' is a file, not a folder"),
                             ("demo", notes, "is an existing file, not a run folder"),
                             ("demo", notes / "run", "notes.txt' is a file, not a folder")):
        assert main([cmd, "--out", str(out), "--cups", "2"]) == 2
        captured = capsys.readouterr()
        assert captured.err.startswith(f"seriate {cmd}: error: ") and needle in captured.err, captured.err
        assert len(captured.err.splitlines()) == 1 and "matches" not in captured.out  # nothing was run
    assert notes.read_text() == "not a folder\n"


def test_record_into_a_folder(tmp_path, capsys):
    """`--out DIR` writes DIR/features.npz (it wrote DIR.npz beside the folder)."""
    d = tmp_path / "streams"
    d.mkdir()
    assert main(["record", "--out", str(d), "--cups", "2", "--strategy", "pairing", "--source", "ground_truth"]) == 0
    assert f"feature stream: {d / 'features.npz'}" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["streams"]
    assert len(load_stream(d / "features.npz")) > 100
