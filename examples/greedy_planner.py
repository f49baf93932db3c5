"""A plain greedy task planner over the GoalSampler protocol only (no MCTS): the sampler is not
tied to our search. Feasibility of each (option, goal) is checked by our option refiner, and the
plan is executed and verified.

    python examples/greedy_planner.py [--sampler learned|geometric] [--seed 0]
"""
from _common import sampler_from_args
from tamp import World, load_problem
from tamp.adapters import greedy_plan
from tamp.domains.stack.contact import symbolic_state
from tamp.domains.stack.execute import execute
from tamp.domains.stack.options import apply, goal_reached, legal_actions
from tamp.domains.stack.refine import OptionRefiner, timed
from tamp.domains.stack.samplers import sampler_observation
from tamp.motion import MotionPlanner, seed_planning
from tamp.plan import Plan, SearchStats
from tamp.protocol import Truth


def main() -> None:
    sampler, name, seed = sampler_from_args(__doc__.splitlines()[0])
    problem = load_problem("problems/stack_obstacle.yaml", seed=seed)
    world = World(problem)
    seed_planning(seed)
    refiner = OptionRefiner(world, MotionPlanner(world, seed=seed), SearchStats())
    start = world.initial_state()
    current = {"state": start, "prev": "none"}
    refined = []  # refinements of the accepted (option, goal) pairs, in plan order

    def observe(symbolic):
        return sampler_observation(world, current["state"], current["prev"])

    def feasible(action, proposal):
        r = refiner.refine(current["state"], action, proposal)
        if r.ok:
            refined.append(r)
            current["state"], current["prev"] = r.end_state, action.labels()[-1]
        return r.ok

    plan = greedy_plan(sampler, observe, feasible, symbolic_state(world, start), legal_actions=legal_actions,
                       apply=apply, goal_reached=lambda s: goal_reached(s, problem.goal),
                       truth=lambda s: Truth(current["state"], s, problem))
    if plan is None:
        raise SystemExit(f"sampler {name}: greedy planner found no plan")
    steps = tuple(timed(s, world) for r in refined for s in r.steps)
    result = execute(world, start, Plan(tuple(a for a, _ in plan), steps))
    print(f"sampler {name}: plan {[str(a) for a, _ in plan]} -> "
          f"{'executed and verified' if result.success else 'FAILED: ' + result.reason}")
    if not result.success:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
