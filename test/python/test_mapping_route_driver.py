"""Route driver: turn-then-drive reaches every waypoint of a route in a kinematic simulation."""
import math

import pytest

from alandr.mapping.route_driver import RouteDriver, RouteDriverParams, route_length


def simulate(driver, pose, dt=0.05, steps=20000):
    x, y, th = pose
    for _ in range(steps):
        v, w = driver.command(x, y, th)
        if driver.done:
            return x, y, th
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
    return None


def test_reaches_all_waypoints():
    route = [(1.0, 0.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)]
    d = RouteDriver(route, RouteDriverParams())
    end = simulate(d, (0.0, 0.0, 2.0))
    assert end is not None, 'route not finished'
    assert math.hypot(end[0] + 1.0, end[1] + 1.0) < RouteDriverParams().goal_tolerance + 1e-9


def test_turns_in_place_first():
    d = RouteDriver([(0.0, 1.0)], RouteDriverParams())
    v, w = d.command(0.0, 0.0, 0.0)
    assert v == 0.0 and w > 0.0


def test_bad_waypoints_are_refused():
    with pytest.raises(ValueError, match='waypoint 1'):
        RouteDriver([(0, 0), (1, float('nan'))], RouteDriverParams())
    with pytest.raises(ValueError):
        RouteDriver([], RouteDriverParams())


def test_route_length():
    assert route_length((0, 0), [(3, 4), (3, 0)]) == pytest.approx(9.0)
