"""Values that used to be accepted and went wrong later (NaN tensors deep in SB3, a 1e-9 kg car training, a
network with a zero-width layer, a 5e22-step budget) are refused when the config is validated, with a message that
names the dotted key; ``racekit train`` answers them with exit 2 and no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.core.spec import MAX_BUDGET_STEPS
from tests.conftest import run_racekit

# (override, the key the message must name, a phrase of the reason)
VEHICLE_CASES = {
    "mass_inf": ("vehicle.mass_kg=inf", "vehicle.mass_kg", "finite number"),
    "mass_nan": ("vehicle.mass_kg=nan", "vehicle.mass_kg", "finite number"),
    "mass_1e12": ("vehicle.mass_kg=1e12", "vehicle.mass_kg", "between 0.05 and 1e+06"),
    "mass_1e-9": ("vehicle.mass_kg=1e-9", "vehicle.mass_kg", "between 0.05 and 1e+06"),
    "torque_inf": ("vehicle.engine.max_torque_nm=inf", "vehicle.engine.max_torque_nm", "finite number"),
    "power_1e9": ("vehicle.engine.max_power_kw=1e9", "vehicle.engine.max_power_kw", "top-fuel dragster"),
    "torque_curve_nan": (
        "vehicle.engine.torque_curve=[[800,0.6],[nan,1.0]]",
        "vehicle.engine.torque_curve.1.0",
        "finite number",
    ),
    "gear_ratio_1e9": ("vehicle.gearbox.ratios=[3.0,1e9]", "vehicle.gearbox.ratios.1", "crawler gear"),
    "air_density": ("+vehicle.aero.air_density=1e6", "vehicle.aero.air_density", "1.225"),
    "wheel_radius": ("vehicle.wheel_radius_m=1e-6", "vehicle.wheel_radius_m", "between 0.005 and 5"),
    "lag_inf": ("vehicle.steering.time_constant_s=inf", "vehicle.steering.time_constant_s", "finite number"),
    "governor_1e6": ("+vehicle.max_speed_mps=1e6", "vehicle.max_speed_mps", "land speed record"),
    # Within each field's own bounds but not one car: the cross-checks name the keys in the message.
    "light_car": ("vehicle.mass_kg=1.0", "engine.max_power_kw / mass_kg", "W/kg"),
    "strong_brakes": ("vehicle.brakes.max_force_n=5e6", "brakes.max_force_n", "g of the car's weight"),
    "inertia": ("vehicle.yaw_inertia_kgm2=1e9", "yaw_inertia_kgm2", "radius of gyration"),
}


@pytest.mark.parametrize("case", VEHICLE_CASES.values(), ids=VEHICLE_CASES.keys())
def test_absurd_vehicle_values_are_refused_naming_the_key(case: tuple[str, str, str]) -> None:
    override, key, reason = case
    with pytest.raises(ConfigError) as caught:
        load_spec([override])
    message = str(caught.value)
    assert key in message and reason in message, message


@pytest.mark.parametrize("arch", ["[64,0]", "[-8]", "[256,70000]"])
def test_net_arch_layers_must_have_units(arch: str) -> None:
    with pytest.raises(ConfigError, match=r"algo\.policy_kwargs\.net_arch\.\d"):
        load_spec([f"algo.policy_kwargs.net_arch={arch}"])


def test_net_arch_without_hidden_layers_is_a_linear_policy() -> None:
    assert load_spec(["algo.policy_kwargs.net_arch=[]"]).algo.params.policy_kwargs.to_sb3()["net_arch"] == []


@pytest.mark.parametrize(
    ("value", "reason"),
    [("5e22", r"at most 1e\+12 steps"), ("10000000000001", "less than or equal to 1000000000000"),
     ("1.5", "whole number"), ("true", "boolean"), ("inf", "whole number"), ("0", "greater than or equal to 1")],
)  # fmt: skip
def test_budget_steps_is_a_whole_number_up_to_1e12(value: str, reason: str) -> None:
    with pytest.raises(ConfigError, match=rf"budget\.steps: .*{reason}"):
        load_spec([f"budget.steps={value}"])


def test_budget_steps_in_float_notation_is_taken() -> None:
    assert load_spec(["budget.steps=5e4"]).budget.steps == 50_000
    assert load_spec([f"budget.steps={MAX_BUDGET_STEPS}"]).budget.steps == MAX_BUDGET_STEPS


def test_train_exits_2_naming_each_bad_key(tmp_path: Path) -> None:
    """One real ``racekit train``: both problems in one message, exit 2, no traceback, no training. (The
    structural sections, budget among them, are checked once the components are valid: budget.steps=5e22 gets the
    same exit 2 on its own.)"""
    result = run_racekit(
        "train", "vehicle.mass_kg=1e12", "algo.policy_kwargs.net_arch=[64,0]",
        f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    for key in ("vehicle.mass_kg", "algo.policy_kwargs.net_arch.1"):
        assert key in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "run" / "models").exists()
