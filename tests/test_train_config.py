"""The three option sets of a training (train.py's flags, train_multi's flags, the ROS training node's private
params) come from the one TrainConfig dataclass (learning/config.py): the same flags, defaults and help."""
import argparse
from dataclasses import fields

import pytest

from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.learning import multi_seed
from turtlebot3_dqn.learning.config import (MULTI_OPTIONS, TRAIN_OPTIONS, TrainConfig, flags_of, help_of, ros_params,
                                            value_type)
from turtlebot3_dqn.tasks.preset import load_task


def _actions(parse_args) -> dict:
    """{dest: argparse action} of a CLI's parser, caught as its parse_args builds it."""
    seen = {}
    real = argparse.ArgumentParser.parse_args

    def catch(self, argv=None, namespace=None):
        seen.update((a.dest, a) for a in self._actions)
        raise SystemExit(0)
    argparse.ArgumentParser.parse_args = catch
    try:
        with pytest.raises(SystemExit):
            parse_args([])
    finally:
        argparse.ArgumentParser.parse_args = real
    return seen


TRAIN, MULTI = _actions(train_cli.parse_args), _actions(multi_seed.parse_args)


def test_every_option_field_is_a_flag_of_train_with_its_default_and_help():
    cli_fields = {f.name for f in fields(TrainConfig) if f.metadata["cli"]}
    assert cli_fields == set(TRAIN_OPTIONS)
    for name in TRAIN_OPTIONS:
        f = {f.name: f for f in fields(TrainConfig)}[name]
        action = TRAIN[name]
        assert tuple(action.option_strings) == flags_of(name), name
        assert action.help.startswith(f.metadata["help"]) or action.help.startswith("no " + f.metadata["help"]), name
        if value_type(name) is bool:
            assert action.default is f.default, name
        elif name != "save_dir":  # required: no default
            assert action.default == f.default and action.type is value_type(name), name


def test_train_multi_flags_are_the_same_as_trains():
    assert set(MULTI_OPTIONS) < set(TRAIN_OPTIONS)
    for name in MULTI_OPTIONS:
        t, m = TRAIN[name], MULTI[name]
        assert t.option_strings == m.option_strings and t.default == m.default and t.type == m.type, name
        assert m.help.startswith(t.help) and m.help.startswith(help_of(name, name == "save_dir")), name
    assert TRAIN["preset"].help == MULTI["preset"].help == help_of("task")
    assert MULTI["save_dir"].required and TRAIN["preset"].option_strings == ["--preset", "--task"]
    assert TRAIN["algorithm"].option_strings == ["--algo", "--algorithm"]


def test_the_flags_and_defaults_are_the_ones_users_know():
    expect = {"algorithm": "d3qn", "episodes": 3000, "seed": 0, "save_every": 10, "success_window": 100,
              "noise_seeding": "per_reset", "world": "", "resume": None, "stop_at_success": None, "plateau": None,
              "tensorboard": True, "overwrite": False, "fast": False}
    assert {k: TRAIN[k].default for k in expect} == expect
    assert TRAIN["tensorboard"].option_strings == ["--no-tensorboard"]
    args = train_cli.parse_args(["--task", "stage_2", "--algorithm", "dqn", "--save-dir", "x", "--no-tensorboard"])
    assert (args.preset, args.algorithm, args.save_dir, args.tensorboard) == ("stage_2", "dqn", "x", False)


def test_the_ros_params_come_from_the_same_fields_in_the_order_the_node_records_them():
    specs = ros_params("stage_3")
    assert [param for _name, param, _typ, _default in specs] == [
        "preset", "algorithm", "episodes", "seed", "save_dir", "save_every", "resume", "stop_at_success", "overwrite",
        "scan_timeout"]
    defaults = {param: default for _name, param, _typ, default in specs}
    assert defaults == {"preset": "stage_3", "algorithm": "dqn", "episodes": 3000, "seed": 0, "save_dir": "",
                        "save_every": 10, "resume": "", "stop_at_success": -1.0, "overwrite": False,
                        "scan_timeout": 10.0}
    for name, _param, typ, _default in specs:
        assert name == "task" or typ is value_type(name)


def test_a_config_takes_a_resolved_task_only():
    assert TrainConfig(task=load_task("stage_1")).task.name == "stage_1"
    with pytest.raises(TypeError, match=r"TrainConfig: task must be a resolved Task \(tasks\.preset\.load_task"):
        TrainConfig(task="stage_1")
