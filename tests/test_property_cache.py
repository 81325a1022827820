"""CoolProp's answers kept between processes (dropsph.properties.PropsSI)."""

import json
import subprocess
import sys

import pytest
from CoolProp.CoolProp import PropsSI as coolprop

from dropsph import properties

QUESTIONS = [("T", "P", 101325.0, "Q", 0, "Water"), ("D", "T", 300.0, "P", 101325.0, "Water"),
             ("V", "T", 412.5, "P", 2.0e5, "Air"), ("I", "T", 293.15, "Q", 0, "Water")]


@pytest.fixture
def answers(tmp_path, monkeypatch):
    monkeypatch.setenv(properties.CACHE_ENV, str(tmp_path / "cache"))
    return properties._Answers


def test_kept_answers_are_coolprop_s_to_the_bit(answers):
    first = answers()
    assert [first(*q) for q in QUESTIONS] == [coolprop(*q) for q in QUESTIONS]
    first.keep()
    kept = json.loads(first.path.read_text())
    assert len(kept) == len(QUESTIONS)
    second = answers()
    assert [second(*q) for q in QUESTIONS] == [coolprop(*q) for q in QUESTIONS]
    assert second.new == {}  # every answer came from the file


def test_a_damaged_file_is_asked_again_and_mended(answers):
    first = answers()
    first(*QUESTIONS[0])
    first.keep()
    first.path.write_text('{"broken": ')
    second = answers()
    assert second(*QUESTIONS[0]) == coolprop(*QUESTIONS[0]) and len(second.new) == 1
    second.keep()
    assert len(json.loads(second.path.read_text())) == 1


def test_answers_are_merged_with_those_of_another_process(answers):
    one, two = answers(), answers()
    one(*QUESTIONS[0]), two(*QUESTIONS[1])
    one.keep(), two.keep()
    assert len(json.loads(one.path.read_text())) == 2


def test_an_unwritable_or_disabled_cache_still_answers(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(properties.CACHE_ENV, str(blocker / "cache"))
    a = properties._Answers()
    assert a(*QUESTIONS[1]) == coolprop(*QUESTIONS[1])
    a.keep()  # no error
    monkeypatch.setenv(properties.CACHE_ENV, "")
    b = properties._Answers()
    assert b(*QUESTIONS[1]) == coolprop(*QUESTIONS[1]) and b.path is None


def test_a_process_with_kept_tables_does_not_load_coolprop(tmp_path):
    code = ("import sys; from dropsph import properties as p; "
            "print(p.boiling_point(), float(p.latent_heat(330.0)), p.air(350.0).conductivity, p.water_liquid(310.0).density, "
            "'CoolProp' in sys.modules)")
    env = {**__import__("os").environ, properties.CACHE_ENV: str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout.split()
            for _ in range(2)]
    assert runs[0][-1] == "True" and runs[1][-1] == "False"
    assert runs[0][:-1] == runs[1][:-1]
