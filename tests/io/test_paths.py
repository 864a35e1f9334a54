"""Tests of inerter.io.paths: the checks of an output file or folder."""

from __future__ import annotations

import os

import pytest

from inerter.errors import InputError



def _refused(check, name, path, **kw):
    """The message of `check(name, path, ...)`'s refusal, which names `name` as its option."""
    with pytest.raises(InputError) as error:
        check(name, path, **kw)
    assert error.value.option == name and str(error.value).startswith(f"{name} ")
    return str(error.value)


def test_an_output_file_may_be_new_or_replaced_but_not_an_input_nor_a_folder_nor_a_link(tmp_path):
    from inerter.io.paths import check_output_file

    source = tmp_path / "hw.toml"
    source.write_text("x")
    check_output_file("output", tmp_path / "new.csv", inputs=[source, tmp_path / "absent.AT2"])
    (tmp_path / "old.csv").write_text("")
    check_output_file("csv", tmp_path / "old.csv", inputs=[source])  # an existing output is replaced
    assert _refused(check_output_file, "output", source, inputs=[source]) == (
        f"output {source}: is an input of this run ({source}); choose another output path")
    os.link(source, tmp_path / "hard.toml")  # the same file by another name
    assert "is an input of this run" in _refused(check_output_file, "plot", tmp_path / "hard.toml", inputs=[source])
    (tmp_path / "link.csv").symlink_to(tmp_path / "old.csv")
    assert _refused(check_output_file, "csv", tmp_path / "link.csv") == (
        f"csv {tmp_path / 'link.csv'}: is a symbolic link; give the path of a regular file")
    assert _refused(check_output_file, "output", tmp_path) == (
        f"output {tmp_path}: is not a regular file (a directory, pipe or device); give the path of a file")
    assert _refused(check_output_file, "rerun", source / "x.rrd") == f"rerun {source / 'x.rrd'}: {source} is not a folder"


def test_an_output_folder_may_be_new_or_a_folder_but_not_a_file_nor_an_input(tmp_path):
    from inerter.io.paths import check_output_folder

    check_output_folder("output", tmp_path / "new" / "deeper")
    check_output_folder("output", tmp_path)
    (tmp_path / "f").write_text("")
    assert _refused(check_output_folder, "output", "  ") == "output '': an empty path; give the path of a folder"
    assert _refused(check_output_folder, "recordings", tmp_path / "f") == (
        f"recordings {tmp_path / 'f'}: is a file, not a folder; give the path of a folder")
    assert _refused(check_output_folder, "output", tmp_path, inputs=[tmp_path]) == (
        f"output {tmp_path}: is an input of this run; choose another folder")
    assert _refused(check_output_folder, "output", tmp_path / "f" / "sub") == (
        f"output {tmp_path / 'f' / 'sub'}: {tmp_path / 'f'} is not a folder")


def test_a_read_only_folder_is_refused_even_for_root(tmp_path, monkeypatch):
    from inerter.io.paths import check_output_file, check_output_folder

    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if os.path.basename(p) == "ro" else
                        real_access(p, mode, **kw))
    (tmp_path / "ro").mkdir()
    assert _refused(check_output_file, "csv", tmp_path / "ro" / "x.csv") == (
        f"csv {tmp_path / 'ro' / 'x.csv'}: folder {tmp_path / 'ro'} is not writable")
    assert _refused(check_output_folder, "output", tmp_path / "ro" / "out").endswith(
        f"folder {tmp_path / 'ro'} is not writable")


def test_a_folder_the_file_system_refuses_is_refused_though_its_permissions_allow_it(tmp_path, monkeypatch, capsys):
    # /sys as root: os.access says writable, the kernel says no (the Rerun SDK then failed with
    # an internal error after the whole run)
    import tempfile

    from inerter.cli.main import main
    from inerter.io.paths import check_output_file

    (tmp_path / "sysfs").mkdir()
    real = tempfile.TemporaryFile

    def refusing(*args, dir=None, **kwargs):
        if dir is not None and os.path.basename(dir) == "sysfs":
            raise PermissionError(13, "Permission denied")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "TemporaryFile", refusing)
    assert _refused(check_output_file, "rerun", tmp_path / "sysfs" / "x.rrd") == (
        f"rerun {tmp_path / 'sysfs' / 'x.rrd'}: folder {tmp_path / 'sysfs'} takes no files (Permission denied); "
        "choose another path")
    status = main(["simulate", "models/fig4-single/fig4-single.toml", "--motion", "sine:ap=0.5g,Tp=0.5",
                   "--engine", "mujoco", "--rerun", str(tmp_path / "sysfs" / "x.rrd")])
    captured = capsys.readouterr()
    assert status == 2 and captured.out == "" and captured.err.count("\n") == 1 and "takes no files" in captured.err
