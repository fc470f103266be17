import textwrap

import pytest

from toolkit.config.loading import load_experiment
from toolkit.config.overrides import apply_override
from toolkit.errors import ConfigError


def _write(tmp_path, text):
    path = tmp_path / "exp.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_registered_names_expand_to_full_specs(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop, {name: intel, when_available: true}]
        backends: [odometry]
    """)
    exp = load_experiment(path)
    assert exp.datasets[0].source == "simulated" and exp.datasets[0].world == "office-loop"
    assert exp.datasets[1].source == "carmen" and exp.datasets[1].when_available
    assert exp.datasets[1].path == "carmen/intel-corrected.log.gz"
    assert exp.backends[0].params == {"start_at_initial_pose": True}  # resolved defaults
    assert exp.output_dir == "results/t"


def test_misspelled_backend_param_names_field_line_and_suggestion(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends:
          - name: odometry
            params: {start_at_initial_pos: false}
    """)
    with pytest.raises(ConfigError) as err:
        load_experiment(path)
    msg = str(err.value)
    assert f"{path}:6" in msg
    assert "backends[0].params.start_at_initial_pos" in msg
    assert "did you mean 'start_at_initial_pose'" in msg


def test_misspelled_top_level_field(tmp_path):
    path = _write(tmp_path, """
        name: t
        seed: [1]
        datasets: [office-loop]
        backends: [odometry]
    """)
    with pytest.raises(ConfigError, match=r"exp.yaml:3: seed: unknown field; did you mean 'seeds'"):
        load_experiment(path)


def test_unknown_backend_suggests_closest(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends: [odometri]
    """)
    with pytest.raises(ConfigError, match=r"backends\[0\]\.name: unknown backend 'odometri'; did you mean 'odometry'"):
        load_experiment(path)


def test_every_problem_is_reported(tmp_path):
    path = _write(tmp_path, """
        name: t
        seeds: [x]
        datasets: [{name: a, source: simulated, world: offce-loop}, {name: b, source: carmn}]
        backends: [odometry]
    """)
    with pytest.raises(ConfigError) as err:
        load_experiment(path)
    lines = str(err.value).splitlines()
    assert any("datasets[0].world" in l and "did you mean 'office-loop'" in l for l in lines)
    assert any("datasets[1].source" in l and "did you mean 'carmen'" in l for l in lines)
    assert any("seeds[0]" in l for l in lines)


def test_simulator_params_are_validated(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [{name: a, source: simulated, world: office-loop, params: {no_such_knob: 1}}]
        backends: [odometry]
    """)
    with pytest.raises(ConfigError, match=r"datasets\[0\]\.params\.no_such_knob: unknown field"):
        load_experiment(path)


def test_overrides_apply_before_validation(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends: [odometry]
    """)
    exp = load_experiment(path, ["seeds=[3, 4]", "backends[0].params.start_at_initial_pose=false",
                                 "datasets[0].seed=7"])
    assert exp.seeds == [3, 4]
    assert exp.backends[0].params["start_at_initial_pose"] is False
    assert exp.datasets[0].seed == 7


def test_bad_override_is_a_config_error():
    with pytest.raises(ConfigError, match="expected path=value"):
        apply_override({}, "seeds")
    with pytest.raises(ConfigError, match="no list item"):
        apply_override({"seeds": [1]}, "seeds[5]=2")


def test_invalid_yaml_names_the_line(tmp_path):
    path = _write(tmp_path, "name: t\ndatasets: [office-loop\nbackends: x\n")
    with pytest.raises(ConfigError, match=r"exp.yaml:\d+: invalid YAML"):
        load_experiment(path)


def test_backend_defaults_apply_under_all_and_entries_override_them(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends: all
        backend_defaults:
          ekf: {update: sparse}
        """)
    specs = {b.name: b for b in load_experiment(path).backends}
    assert specs["ekf"].params["update"] == "sparse"
    assert specs["fastslam"].params["particles"] == 100  # untouched: its own default
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends:
          - {name: ekf, params: {update: filterpy}}
          - {name: ekf, label: other}
        backend_defaults:
          ekf: {update: sparse, confirm_after: 2}
        """)
    first, second = load_experiment(path).backends
    assert first.params["update"] == "filterpy" and first.params["confirm_after"] == 2
    assert second.params["update"] == "sparse"


def test_backend_defaults_name_an_unknown_backend(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends: [odometry]
        backend_defaults:
          ekff: {update: sparse}
        """)
    with pytest.raises(ConfigError, match="backend_defaults.*ekff"):
        load_experiment(path)


def test_backend_defaults_with_a_bad_parameter_name_the_field(tmp_path):
    path = _write(tmp_path, """
        name: t
        datasets: [office-loop]
        backends: [ekf]
        backend_defaults:
          ekf: {update: dense}
        """)
    with pytest.raises(ConfigError, match="update"):
        load_experiment(path)
