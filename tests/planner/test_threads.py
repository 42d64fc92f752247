"""Half of each population scored on a helper thread (planner.threads): the same terms as in
one thread, to the bit; safe in the child of a fork pool and from two Python threads at once."""

import multiprocessing
import os
import subprocess
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from uavplan.planner import threads
from uavplan.planner.planning import make_plan
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import Scenario, load_scenario

MAX_FE = 1500


def _population(problem, seed):
    """Random individuals, and the same ones pulled towards the straight line (smoother curves
    that keep more limits), so that every term and branch of the kernel is exercised."""
    X = problem.sample(30, np.random.default_rng(seed))
    line = np.linspace(problem.start, problem.goal, problem.n_free + 2)[1:-1].ravel()
    return np.concatenate([X, line + 0.05 * (X - line)])


@pytest.mark.parametrize("spacing", ["arc", "parameter"])
def test_a_shared_population_scores_as_in_one_thread(paper_dict, spacing, monkeypatch):
    paper_dict["path"]["spacing"] = spacing
    problem = PathProblem(Scenario.model_validate(paper_dict))
    X = _population(problem, seed=5)
    monkeypatch.setattr(threads, "_enabled", True)
    shared = problem.terms(X)
    monkeypatch.setattr(threads, "_enabled", False)
    alone = problem.terms(X)
    assert np.array_equal(shared, alone)
    assert alone[:, 4].max() > 0 and (alone[:, 4] == 0).any()  # broken and kept limits both
    rows = np.concatenate([problem.terms(X[k : k + 1]) for k in range(len(X))])
    assert np.array_equal(rows, alone)


@pytest.mark.parametrize("count", [1, 7, 8, 25, 101])
def test_share_does_every_index_once(count, monkeypatch):
    monkeypatch.setattr(threads, "_enabled", True)
    done = np.zeros(count, int)
    who = set()

    def work(first, stop):
        done[first:stop] += 1
        who.add(threading.get_ident())

    threads.share(work, count)
    assert (done == 1).all()
    assert len(who) <= (2 if count >= threads.MIN_SHARED else 1)


def test_an_error_in_either_half_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(threads, "_enabled", True)

    def work(first, stop):
        if first > 0:
            raise ValueError("second half")

    with pytest.raises(ValueError, match="second half"):
        threads.share(work, 20)


def _plan_cost(seed):
    return make_plan(load_scenario("paper-table3"), seed=seed, max_fe=MAX_FE)["cost"]


def _helper_runs() -> bool:
    """Whether the second half runs on a live helper while the first is still running."""
    started = threading.Event()
    seen = []

    def work(first, stop):
        if first == 0:
            seen.append(started.wait(20))
        else:
            started.set()

    threads.share(work, 20)
    return seen == [True]


def test_the_child_of_a_fork_pool_plans_after_its_parent_shared_work(monkeypatch):
    monkeypatch.setattr(threads, "_enabled", True)
    parent = [_plan_cost(s) for s in (1, 2)]
    assert _helper_runs()  # the parent's helper thread is alive as it forks
    with multiprocessing.get_context("fork").Pool(2) as pool:
        children = pool.map_async(_plan_cost, (1, 2)).get(timeout=60)
        assert pool.apply_async(_helper_runs).get(timeout=60)  # the child has its own
    assert children == parent


def test_two_python_threads_plan_at_once_as_one_after_the_other():
    seeds = (3, 4, 5, 6)
    alone = [_plan_cost(s) for s in seeds]
    with ThreadPoolExecutor(2) as ex:
        together = list(ex.map(_plan_cost, seeds))
    assert together == alone


def test_a_pool_of_several_workers_scores_in_one_thread(monkeypatch):
    assert threads.pool_initializer(1) is None
    monkeypatch.setattr(threads, "_enabled", True)
    threads.pool_initializer(2)()
    who = set()
    threads.share(lambda first, stop: who.add(threading.get_ident()), 100)
    assert who == {threading.get_ident()}


@pytest.mark.parametrize("value, enabled", [("1", False), ("2", True)])
def test_uavplan_kernel_threads_1_keeps_the_kernel_in_the_calling_thread(value, enabled):
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one core: the helper is off whatever the variable says")
    env = {**os.environ, "UAVPLAN_KERNEL_THREADS": value}
    code = "from uavplan.planner import threads; print(threads._enabled)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == str(enabled)
