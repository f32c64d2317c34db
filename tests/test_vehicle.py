"""Fidelity of the articulated loader against the no-slip kinematics (shared/reference)."""

import math

import numpy as np
import pymunk
import pytest

from mine_nav_env import MineNavEnv
from mine_nav_env.sim.vehicle import ArticulatedVehicle, VehicleConfig
from mine_nav_env.sim.world import PhysicsConfig

DT = PhysicsConfig().dt / PhysicsConfig().substeps


def _run(vehicle: ArticulatedVehicle, space: pymunk.Space, seconds: float, record=None) -> None:
    for i in range(round(seconds / DT)):
        if i % PhysicsConfig().substeps == 0:
            vehicle.update_drive()
        vehicle.before_substep(DT)
        space.step(DT)
        if record is not None:
            record(vehicle)


def _articulate_to(vehicle: ArticulatedVehicle, space: pymunk.Space, target: float) -> None:
    rate = vehicle.config.max_articulation_rate
    while abs(target - vehicle.articulation) > 1e-4:
        err = target - vehicle.articulation
        vehicle.command(math.copysign(min(rate, abs(err) / DT), err), 0.0)
        _run(vehicle, space, DT)
    vehicle.command(0.0, 0.0)


def _fit_circle(pts: np.ndarray) -> float:
    a = np.column_stack([2 * pts, np.ones(len(pts))])
    cx, cy, k = np.linalg.lstsq(a, (pts**2).sum(1), rcond=None)[0]
    return math.sqrt(k + cx * cx + cy * cy)


def test_reference_radius_formula() -> None:
    assert VehicleConfig().turning_radius(math.radians(40)) == pytest.approx(5.101, abs=1e-3)


@pytest.mark.parametrize("gamma_deg", [20.0, 40.0, -30.0])
def test_held_articulation_front_axle_circle_radius_within_3_percent(gamma_deg: float) -> None:
    space = pymunk.Space()
    v = ArticulatedVehicle(space, VehicleConfig(), 0.0, 0.0, 0.0)
    _articulate_to(v, space, math.radians(gamma_deg))
    v.command(0.0, 2.0)
    pts, gammas = [], []

    def rec(veh: ArticulatedVehicle) -> None:
        pts.append(tuple(veh.front.local_to_world((veh.config.front_axle_to_joint, 0.0))))
        gammas.append(veh.articulation)

    _run(v, space, 8.0)  # reach speed
    _run(v, space, 25.0, rec)
    gamma = float(np.mean(gammas))
    assert abs(gamma - math.radians(gamma_deg)) < math.radians(1.5), "the motor holds the articulation"
    expected = v.config.turning_radius(gamma)
    assert _fit_circle(np.array(pts)) == pytest.approx(expected, rel=0.03)


def test_heading_rate_follows_kinematics_while_articulating() -> None:
    space = pymunk.Space()
    v = ArticulatedVehicle(space, VehicleConfig(), 0.0, 0.0, 0.0)
    _articulate_to(v, space, math.radians(-20))
    v.command(0.0, 2.5)
    _run(v, space, 6.0)
    rate = v.config.max_articulation_rate
    v.command(rate, 2.5)
    errors = []
    for _ in range(40):
        th0, g0 = v.front.angle, v.articulation
        _run(v, space, DT)
        measured = (v.front.angle - th0) / DT
        g_dot = (v.articulation - g0) / DT
        predicted = v.config.heading_rate(v.speed, 0.5 * (g0 + v.articulation), g_dot)
        errors.append(measured - predicted)
        scale = abs(predicted)
    assert g_dot == pytest.approx(rate, rel=0.05), "articulation rate follows the rate-limited command"
    assert np.sqrt(np.mean(np.square(errors))) < 0.05 * max(scale, 0.1)


def test_articulating_at_standstill_turns_both_bodies() -> None:
    space = pymunk.Space()
    v = ArticulatedVehicle(space, VehicleConfig(), 0.0, 0.0, 0.0)
    v.command(v.config.max_articulation_rate, 0.0)
    _run(v, space, 1.0)
    g = v.articulation
    assert g == pytest.approx(v.config.max_articulation_rate, rel=0.05)
    # theta_f / gamma = L2 / (L1 + L2) at small angles (integrating the kinematic rates)
    c = v.config
    assert v.front.angle == pytest.approx(
        g * c.rear_axle_to_joint / (c.front_axle_to_joint + c.rear_axle_to_joint), rel=0.05
    )


def test_articulation_limit_and_top_speed() -> None:
    space = pymunk.Space()
    v = ArticulatedVehicle(space, VehicleConfig(), 0.0, 0.0, 0.0)
    v.command(10.0, 100.0)  # far beyond both limits: clipped
    assert v.articulation_rate_command == pytest.approx(v.config.max_articulation_rate)
    assert v.speed_command == pytest.approx(v.config.max_speed)
    _run(v, space, 12.0)
    assert abs(v.articulation) <= v.config.max_articulation + math.radians(0.5)
    assert v.speed == pytest.approx(v.config.max_speed, rel=0.02)


def test_brakes_to_standstill() -> None:
    space = pymunk.Space()
    v = ArticulatedVehicle(space, VehicleConfig(), 0.0, 0.0, 0.0)
    v.command(0.0, 4.0)
    _run(v, space, 8.0)
    v.command(0.0, 0.0)
    _run(v, space, 4.0)
    assert abs(v.speed) < 0.02


def test_bad_vehicle_config() -> None:
    with pytest.raises(ValueError, match="front_mass"):
        VehicleConfig(front_mass=-1.0)
    with pytest.raises(ValueError, match="axles"):
        VehicleConfig(front_axle_to_joint=5.0)


def test_chipmunk_adapter_matches_pymunk() -> None:
    """The vehicle reaches into pymunk's internals through one adapter: every name it needs exists,
    and reading and writing through it agrees with pymunk's public API. A pymunk release that
    changes those internals fails here, by name."""
    from mine_nav_env.sim import chipmunk

    assert chipmunk.missing() == [], f"pymunk {pymunk.version} changed the internals the vehicle uses"
    space = pymunk.Space()
    body = pymunk.Body(2.0, 3.0)
    space.add(body)
    cp, h = chipmunk.lib, chipmunk.body(body)
    cp.cpBodySetPosition(h, (1.5, -2.0))
    cp.cpBodySetAngle(h, 0.3)
    assert tuple(body.position) == (1.5, -2.0) and body.angle == 0.3
    body.angular_velocity = 0.7
    assert cp.cpBodyGetAngularVelocity(h) == 0.7
    body.velocity = (1.0, 0.0)
    cp.cpSpaceStep(chipmunk.space(space), 0.5)
    assert body.position.x == pytest.approx(2.0) and body.angle == pytest.approx(0.65)
    motor = pymunk.SimpleMotor(body, space.static_body, 0.0)
    cp.cpSimpleMotorSetRate(chipmunk.constraint(motor), 1.25)
    assert motor.rate == 1.25


def test_a_replaced_world_leaves_no_body_in_its_space() -> None:
    # a space collected with its bodies in one cycle may be freed after them, and pymunk's
    # spacefree then reads freed memory: the env empties the old space before dropping it
    env = MineNavEnv(scenario="straight", task={"start_along_route": 1.0})
    env.reset(seed=0)
    first_space = env.unwrapped._world.space
    env.reset(seed=1)
    assert not list(first_space.bodies) and not list(first_space.constraints)
    assert list(env.unwrapped._world.space.bodies)  # the new world's loader
    env.close()
    assert not list(env.unwrapped._world.space.bodies)
