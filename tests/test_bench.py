"""``morphval bench``'s figures are ratios of timings taken in one run (no timed
assertions: the machines are shared and noisy)."""
import math

from morphval import bench


def test_closed_loop_and_batch_figures_are_positive_ratios():
    doc = bench.closed_loop(duration=0.05)
    assert set(doc) >= {"cart_pole", "rotary_pendulum", "pendubot", "two_link"}
    for r in doc.values():
        assert math.isfinite(r["ratio"]) and r["ratio"] > 0
    b = bench.batched(nsim=4, duration=0.05)
    assert b["nsim"] == 4 and b["ratio"] > 0


def test_batched_closed_loop_is_bit_identical_to_single_rollouts():
    import numpy as np

    import controllers
    from morphval.sim import batch
    from morphval import systems
    from morphval.sim.simulate import simulate

    system = systems.get("cart_pole")
    law = controllers.make("controlled_lagrangian", system, "full")
    q0 = np.array([[0.5, 0.2], [-1.0, -0.1], [0.0, 0.3]])
    _, q, _ = batch.closed_loop(system, law, q0, np.zeros_like(q0), 0.5)
    for i in range(3):
        one = simulate(system, controller=law, q0=q0[i], duration=0.5)
        np.testing.assert_array_equal(one.q, q[:, i, :])
