"""Navigation fixtures: a fixed, explicit yard (every pose given) and the NavWorld built from it."""
import copy

import pytest
import yaml

from tamp.problem import problem_from_dict

ROOT_PROBLEM = "problems/navigate.yaml"

# Barrel at (2, 0), the robot 4 m west of it facing east; one clutter box between them.
EXPLICIT = {
    "name": "nav_fixture", "domain": "navigate", "episode_time_limit_s": 20,
    "yard": {"size": [8.0, 8.0]},
    "robot": {"start": [-2.0, 0.0, 0.0]},
    "objects": {
        "barrel": {"shape": "cylinder", "size": [0.6, 0.6, 0.9], "color": [0.1, 0.3, 0.9], "position": [2.0, 0.0]},
        "barricade": {"shape": "box", "size": [1.2, 0.25, 0.8], "color": "white", "position": [-2.0, 2.8], "yaw": 0.0},
        "pylon": {"shape": "cone", "size": [0.5, 0.5, 0.75], "color": "orange", "position": [2.5, -2.8]},
        "block": {"shape": "box", "size": [0.5, 0.5, 0.5], "color": "red", "position": [-2.5, -2.8], "yaw": 0.3},
    },
    "clutter": {"count": 0},
    "standoff": {"gap": 0.4, "distance_tol": 0.2, "facing_tol_deg": 11.5},
    "goal": {"investigate": "barrel"},
}


def nav_data(**changes) -> dict:
    """A deep copy of the explicit yard with top-level sections replaced."""
    data = copy.deepcopy(EXPLICIT)
    data.update(changes)
    return data


@pytest.fixture(scope="session")
def nav_problem():
    return problem_from_dict(nav_data(), "<nav fixture>", 0)


@pytest.fixture(scope="session")
def nav_world(nav_problem):
    from tamp.domains.navigate.world import NavWorld
    return NavWorld(nav_problem)


def write_yaml(path, data) -> str:
    path.write_text(yaml.safe_dump(data))
    return str(path)
