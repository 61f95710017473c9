"""pomdp-py's POMCP on its own Tiger at depth 10: simulations per second against simulations per
step, the peer rate that docs/solver.md plots beside POMCPOW's queries per second.

pomdp-py is not a dependency of this project. Run it in a throwaway virtual environment:

    python3 -m venv /tmp/pomdp-venv && /tmp/pomdp-venv/bin/pip install pomdp-py==1.3.5.1
    /tmp/pomdp-venv/bin/python benches/reference/pomdp_py_tiger.py > pomdp_py_tiger.json

Each budget plans a few steps of the real action-observation loop (POMCP keeps and prunes its
tree between steps, as pomdp-py's own Tiger example does) and reports the total simulations over
the total planning time that POMCP itself measures (wall clock, one thread).
"""

import contextlib
import json
import random
import sys

import pomdp_py
from pomdp_py.problems.tiger.tiger_problem import TigerObservation, make_tiger

# (simulations per step, steps planned): fewer steps for the costly budgets.
BUDGETS = [(1_000, 20), (10_000, 8), (100_000, 3), (1_000_000, 1)]


def rate(num_sims, steps, seed):
    random.seed(seed)
    tiger = make_tiger(init_state="tiger-left")
    init = tiger.agent.belief
    tiger.agent.set_belief(
        pomdp_py.Particles.from_histogram(init, num_particles=1000), prior=True
    )
    planner = pomdp_py.POMCP(
        max_depth=10,
        discount_factor=0.95,
        num_sims=num_sims,
        exploration_const=100,
        rollout_policy=tiger.agent.policy_model,
        show_progress=False,
    )
    sims, seconds = 0, 0.0
    for _ in range(steps):
        action = planner.plan(tiger.agent)
        sims += planner.last_num_sims
        seconds += planner.last_planning_time
        obs = TigerObservation(tiger.env.state.name)
        tiger.agent.update_history(action, obs)
        planner.update(tiger.agent, action, obs)
    return {"sims_per_step": num_sims, "steps": steps, "sims_per_sec": sims / seconds}


def main():
    only = {int(a) for a in sys.argv[1:]}
    # pomdp-py prints its particle reinvigorations on stdout: keep stdout for the JSON.
    with contextlib.redirect_stdout(sys.stderr):
        rows = [rate(q, n, seed=3) for q, n in BUDGETS if not only or q in only]
    json.dump({"planner": "pomdp-py POMCP", "version": "1.3.5.1", "problem": "tiger",
               "max_depth": 10, "rows": rows}, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
