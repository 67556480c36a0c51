"""The Argos controller in PCBL (controllers/argos/), first part: leg positioning,
posture control (the six balances of equation 3.5, Algorithm 3.1), the step cycle
(Step, LegDescent) and the token gait with the CCN adjustment (sections 3.4-3.6,
3.7.1).  On flat ground the same program walks both robots of the `argos` simulator
(Figure 3.1's Argos and Figure 3.21's spider) with no fall and a positive stability
margin at every slice (what Rule 3.1 with the workspace restriction of Figure 3.10
promises), and settles into a tripod gait.

The distances asserted are loose bounds (about a tenth of what the controller walks
now: some 1,480 cm in 1000 slices on either robot, from the reference posture and
from random postures, seeds 0-19); the margins are the dissertation's promise
(positive), not the values measured (at least 6 cm over those seeds)."""
from __future__ import annotations

import contextlib
import io
import re

import pytest
from conftest import CONTROLLERS

from pcbl import api
from pcbl.cli import main as cli_main

HERE = CONTROLLERS / "argos"
TOP = HERE / "argos.pcbl"
FILES = sorted(p.name for p in HERE.glob("*.pcbl"))
LEGS = range(1, 7)
TRIPODS = ({1, 4, 5}, {2, 3, 6})
SLICES = 1000


@pytest.fixture
def program(compiled) -> api.Program:
    return compiled(TOP)


def walk(program: api.Program, robot: str, seed: int, slices: int = SLICES, **options):
    """Run the controller; returns the summary, the smallest stability margin of any
    slice (read from the sensors), the falls seen and the contacts of every slice."""
    session = program.bind(seed=seed, log=None, sim_options={"robot": robot, **options})
    margin = float("inf")
    fallen = 0
    contacts = []
    for _ in range(slices):
        session.step()
        sensors = session.sensors
        margin = min(margin, sensors["stability_margin"])
        fallen += sensors["fallen"]
        contacts.append(tuple(sensors[f"leg[{leg}].contact"] for leg in LEGS))
    return session.summary(), margin, fallen, contacts


def lift_offs(contacts, leg: int, start: int = 0) -> list[int]:
    return [t for t in range(max(1, start), len(contacts))
            if contacts[t - 1][leg - 1] and not contacts[t][leg - 1]]


# -- the program ---------------------------------------------------------------------

def test_every_file_checks_without_errors_or_warnings():
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        rc = cli_main(["check", *(str(HERE / name) for name in FILES)])
    assert rc == 0, out.getvalue()
    assert "warning" not in out.getvalue()
    assert "argos.pcbl: ok" in out.getvalue()


def test_the_layers_and_behaviors(program):
    assert program.robot_name == "argos"
    assert program.layers == ["legs", "posture", "terrain", "gait", "heading", "path"]
    kinds = {re.sub(r"\[.*", "", name) for name in program.instances}
    assert kinds == {"LegPosition", "Balance", "GestureExecution", "Odometry",
                     "ReferenceModification", "Step", "LegDescent", "RoughGround", "Retract",
                     "FootholdSearch", "SlopeAdaptation", "ObstacleClimbing",
                     "ObstacleDescending", "TokenAssignment", "TokenManager",
                     "HeadingControl", "HeadingBalance", "InitialHeading", "BalanceMargins",
                     "AepPlacement", "PathPlanner"}
    # the dissertation's full controller has 21 kinds and 51 instances; this one 21 and
    # 63 (docs/controllers.md compares them kind by kind)
    assert len(program.instances) == 63
    for kind in ("LegPosition", "Step", "LegDescent", "TokenManager"):
        assert [f"{kind}[{leg}]" for leg in LEGS] == [i for i in program.instances if i.startswith(kind + "[")]


def test_the_robot_is_not_named_in_the_geometry():
    """The geometry comes from the constant sensors only (the same program for both
    robots): no workspace radius or reference position is written in the files."""
    text = "\n".join((HERE / name).read_text() for name in FILES)
    for sensor in ("sensor.workspace_radius", "sensor.workspace_z_min", "sensor.workspace_z_max",
                   "sensor.leg[i].ref_x", "sensor.leg[i].ref_y", "sensor.leg[i].ref_z"):
        assert sensor in text


# -- walking on flat ground ----------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("robot", ["argos", "spider"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_it_walks_forward_without_falls_and_with_a_positive_margin(program, robot, seed):
    summary, margin, fallen, _ = walk(program, robot, seed, posture="random")
    assert summary["falls"] == 0 and fallen == 0
    assert margin > 0.0 and summary["min_stability_margin"] > 0.0
    assert summary["distance"] > 100.0


@pytest.mark.parametrize("robot", ["argos", "spider"])
def test_it_walks_from_the_reference_posture(program, robot):
    summary, margin, fallen, _ = walk(program, robot, 0, slices=300)
    assert summary["falls"] == 0 and fallen == 0
    assert margin > 0.0
    assert summary["distance"] > 30.0


def test_the_same_seed_gives_the_same_walk(program):
    first = walk(program, "argos", 3, slices=200, posture="random")
    second = walk(program, "argos", 3, slices=200, posture="random")
    assert first[0] == second[0] and first[3] == second[3]
    other = walk(program, "argos", 4, slices=200, posture="random")
    assert other[3] != first[3]               # the posture (and so the walk) depends on the seed


# -- the gait ------------------------------------------------------------------------

def tripod_share(contacts, start: int) -> float:
    """The share of the lift-offs after ``start`` that come with the other legs of the
    leg's tripod (lifting within 2 slices of it) and with no leg of the other tripod
    in the air at that moment."""
    good = total = 0
    for tripod, other in (TRIPODS, TRIPODS[::-1]):
        for leg in tripod:
            for t in lift_offs(contacts, leg, start):
                total += 1
                mates = all(any(not contacts[u][m - 1] for u in range(max(0, t - 2), min(len(contacts), t + 3)))
                            for m in tripod - {leg})
                others_down = all(contacts[t][m - 1] for m in other)
                good += mates and others_down
    return good / total


@pytest.mark.slow
@pytest.mark.parametrize("robot", [
    "argos", "spider"])
def test_on_flat_ground_the_free_gait_settles_into_a_tripod(program, robot):
    """From the reference posture (seed 0; the Argos from random postures: 74-100%
    alternation, 83-100% tripod-like lift-offs, measured)."""
    _, _, _, contacts = walk(program, robot, 0)
    # the tripods alternate: between two lift-offs of leg 1, leg 2 lifts once
    ones, twos = lift_offs(contacts, 1, 200), lift_offs(contacts, 2, 200)
    between = [sum(a < t < b for t in twos) for a, b in zip(ones, ones[1:])]
    assert len(ones) > 30
    assert sum(n == 1 for n in between) >= 0.9 * len(between)
    assert tripod_share(contacts, 200) >= 0.9
