import pytest

from toolkit.backend import BackendConfig, OnlineBackend
from toolkit.errors import ConfigError, UnknownNameError
from toolkit.registry import available_backends, get_backend, make_backend, register_backend


def test_builtin_backends_arrive_through_the_entry_point():
    assert "odometry" in available_backends()
    assert get_backend("odometry").needs == frozenset({"odometry"})


def test_unknown_backend_suggests_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'odometry'"):
        get_backend("odometyr")


def test_register_rejects_unknown_needs_and_name_clashes():
    with pytest.raises(ValueError, match="unknown needs"):
        register_backend("x-bad", config=BackendConfig, needs={"lidar"})
    with pytest.raises(ValueError, match="already registered"):
        @register_backend("odometry", config=BackendConfig, needs={"odometry"})
        class Clash(OnlineBackend):
            def start(self, log, rng): ...
            def step(self, k, log): ...


def test_make_backend_validates_params():
    backend = make_backend("odometry", {"start_at_initial_pose": False})
    assert backend.config.start_at_initial_pose is False
    with pytest.raises(ConfigError, match="did you mean 'start_at_initial_pose'"):
        make_backend("odometry", {"start_at_initial_pos": False})
