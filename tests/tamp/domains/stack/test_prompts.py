"""Object-free roles and colour prompts of the stacking domain, and the goal-biased expert's choice."""
from __future__ import annotations

import numpy as np
import pytest

from tamp.domains.stack import prompts
from tamp.domains.stack.expert import Expert, ExpertConfig
from tamp.domains.stack.options import Action, SymbolicState, goal_text, label_vocabulary
from tamp.domains.stack.types import GoalSpec

RGB = {"red": (0.9, 0.1, 0.1), "blue": (0.1, 0.2, 0.9), "cyan": (0.0, 0.9, 0.9)}


def test_every_label_has_a_role_and_roles_do_not_name_colours():
    vocab = label_vocabulary(["red", "blue", "cyan"])
    assert {prompts.role(label) for label in vocab} == set(prompts.ROLES)
    assert prompts.role("pick(red):align") == "pick:align"
    assert prompts.role("place(on=cyan):done") == "place:done"
    assert not any(c in r for r in prompts.ROLES for c in RGB)
    assert set(prompts.KEY_ROLES) <= set(prompts.ROLES)


def test_prompt_is_the_colour_of_the_block_and_its_target():
    np.testing.assert_allclose(prompts.prompt(Action("pick", "cyan"), RGB), [0.0, 0.9, 0.9, 0, 0, 0])
    np.testing.assert_allclose(prompts.prompt(Action("place", "red", "blue"), RGB), [0.9, 0.1, 0.1, 0.1, 0.2, 0.9])
    with pytest.raises(KeyError):
        prompts.prompt(Action("pick", "green"), RGB)  # not in this world


def test_alternatives_are_the_same_kind_over_the_present_blocks():
    assert prompts.alternatives(Action("pick", "red"), list(RGB)) == [Action("pick", b) for b in RGB]
    assert prompts.alternatives(Action("place", "red", "blue"), list(RGB)) == [
        Action("place", "red", "blue"), Action("place", "red", "cyan")]
    assert prompts.option("place(on=blue):align_with_stack", "red", "blue") == Action("place", "red", "blue")


def test_goal_code_and_option_goal_features_read_the_goal():
    tower = GoalSpec(on=(("red", "blue"), ("cyan", "red")))
    code = prompts.goal_code(tower, RGB)
    assert code.shape == (prompts.GOAL_DIM,) and code[0] == 0 and code[1] == 1 and code[2] == pytest.approx(0.5)
    np.testing.assert_allclose(code[3:6], np.mean([RGB["red"], RGB["cyan"]], axis=0), rtol=1e-6)
    stack = prompts.goal_code(GoalSpec(any_stack=2), RGB)
    assert stack[0] == pytest.approx(0.4) and stack[1] == 0
    f = prompts.option_goal(tower, Action("place", "red", "blue"))
    assert f.shape == (prompts.OPTION_GOAL_DIM,) and f[0] == 1 and f[1] == 1 and f[3] == 1
    assert prompts.option_goal(tower, Action("place", "blue", "red"))[0] == 0


def test_goal_text_round_trips():
    for goal in (GoalSpec(on=(("red", "blue"),)), GoalSpec(any_stack=3), GoalSpec(on=(("a", "b"), ("c", "a")))):
        assert prompts.parse_goal(goal_text(goal)) == goal


def test_goal_biased_expert_chooses_the_option_that_makes_progress():
    sym = SymbolicState(("red", "blue", "cyan"), frozenset())
    goal = GoalSpec(on=(("red", "blue"),))
    biased = Expert(lambda s: None, ExpertConfig(goal_bias=1.0))
    assert {biased._choose(sym, goal, np.random.default_rng(s)) for s in range(20)} == {Action("pick", "red")}
    held = SymbolicState(sym.blocks, frozenset(), held="red")
    assert biased._choose(held, goal, np.random.default_rng(0)) == Action("place", "red", "blue")
    uniform = Expert(lambda s: None, ExpertConfig(goal_bias=0.0))
    assert len({uniform._choose(sym, goal, np.random.default_rng(s)) for s in range(40)}) == 3
