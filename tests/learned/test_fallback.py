"""learned.fallback.plan_sampler: the learned sampler alone where it knows every option, else covered by the
domain's geometric sampler for the rest, with one note saying which objects."""
import inspect

from learned.fallback import plan_sampler
from tamp.composite import CoverSampler
from tamp.problem import load_problem


class Knows:
    """A learned sampler's face to the rule: what it cannot imagine, and which options it proposes."""

    source = "w.pt"

    def __init__(self, untrained):
        self.untrained = untrained

    def untrained_objects(self, problem):
        return self.untrained

    def can_propose(self, action):
        return True


def test_a_sampler_that_knows_every_option_plans_alone_and_one_that_does_not_is_covered_with_a_note(capsys):
    problem = load_problem("stack_obstacle")
    alone = Knows(())
    assert plan_sampler(alone, problem, seed=3) is alone and capsys.readouterr().err == ""
    covered = plan_sampler(Knows(("table",)), problem, seed=3)
    assert isinstance(covered, CoverSampler) and type(covered.fallback) is problem_geometric(problem)
    assert "were not trained on placing on table" in capsys.readouterr().err
    assert list(inspect.signature(plan_sampler).parameters) == ["sampler", "problem", "seed"]


def problem_geometric(problem):
    from tamp.registry import domain_of

    return type(domain_of(problem).samplers["geometric"](0))


def test_weights_trained_with_another_arm_plan_with_one_note(capsys):
    sampler = Knows(())
    sampler.trained_robot = "ur5"
    assert plan_sampler(sampler, load_problem("stack_obstacle")) is sampler and capsys.readouterr().err == ""
    assert plan_sampler(sampler, load_problem("stack_panda")) is sampler  # it plans
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trained with the UR5 in their camera images; this problem's arm is the Panda" in err
