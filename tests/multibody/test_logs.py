"""Tests of inerter.multibody.logs: MuJoCo's warnings caught into a list, no log file left."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from inerter.multibody.logs import MAX_WARNINGS, MUJOCO_LOG, capture_warnings, warning_note


def _diverge() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint type='slide'/><geom size='1'/>"
                                           "</body></worldbody></mujoco>")
    data = mujoco.MjData(model)
    data.qpos[0] = np.nan
    mujoco.mj_step(model, data)


def test_a_warning_is_kept_on_one_line_and_no_log_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = mujoco.get_mju_user_warning(), mujoco.MjLogConfig.get().logto_file
    messages: list[str] = []
    with capture_warnings(messages) as caught:
        _diverge()
    assert caught is messages and len(messages) == 1 and messages[0].startswith("Nan, Inf or huge value in QPOS")
    assert "\n" not in messages[0]
    assert not (tmp_path / MUJOCO_LOG).exists()
    assert (mujoco.get_mju_user_warning(), mujoco.MjLogConfig.get().logto_file) == before  # put back


def test_a_log_a_worker_wrote_is_read_into_the_list_and_removed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    messages: list[str] = []
    with capture_warnings(messages):
        Path(MUJOCO_LOG).write_text("WARNING Wed Dec 16 06:22:46 2026: Nan, Inf or huge value in QACC at DOF 2.\n")
    assert messages == ["Nan, Inf or huge value in QACC at DOF 2."] and not (tmp_path / MUJOCO_LOG).exists()


def test_a_log_that_was_there_before_is_left_alone(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path(MUJOCO_LOG).write_text("WARNING earlier: someone else's\n")
    messages: list[str] = []
    with capture_warnings(messages):
        pass
    assert messages == [] and Path(MUJOCO_LOG).read_text() == "WARNING earlier: someone else's\n"


def test_at_most_max_warnings_are_kept(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    messages: list[str] = []
    with capture_warnings(messages):
        for _ in range(MAX_WARNINGS + 5):
            _diverge()
    assert len(messages) == MAX_WARNINGS


def test_the_note_names_the_first_warning_and_counts_the_others():
    assert warning_note([]) == ""
    assert warning_note(["a"]) == "; MuJoCo warned: a"
    assert warning_note(["a", "b", "c"]) == "; MuJoCo warned: a (and 2 more)"
