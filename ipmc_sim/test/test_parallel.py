"""parallel.Workers: the results of the tasks, in order, whether run in worker processes or
in this one."""
import math

from ipmc_sim.parallel import Workers


def test_map_and_imap_give_each_task_s_result_in_order_in_workers_and_alone():
    bases, exponents = [2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0], [1, 2, 3, 4, 5, 6, 7]
    want = [math.pow(b, e) for b, e in zip(bases, exponents)]
    for n in (1, 2):
        with Workers(n) as workers:
            assert (workers.pool is None) == (n == 1)
            assert workers.map(math.pow, bases, exponents) == want
            results = workers.imap(math.pow, bases, exponents)
            assert next(results) == want[0]          # an iterator: results as they come
            assert [want[0]] + list(results) == want
