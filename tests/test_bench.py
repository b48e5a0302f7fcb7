"""``morphval bench``'s figures are ratios of timings taken in one run (no timed
assertions: the machines are shared and noisy)."""
import math

from morphval import bench


def test_closed_loop_and_batch_figures_are_positive_ratios():
    doc = bench.closed_loop(duration=0.05)
    assert set(doc) >= {"cart_pole", "rotary_pendulum", "pendubot", "two_link"}
    for r in doc.values():
        assert math.isfinite(r["ratio"]) and r["ratio"] > 0
    assert all(doc[f"analytic_{n}"]["mujoco_over_analytic"] > 0 for n in ("cart_pole", "two_link"))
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


def test_analytic_engine_agrees_with_a_hand_written_solve_ivp():
    """The engine's ODE is scipy's on the same field: the cart-pole's closed loop from the
    benchmark start ends at the same state over 10 s: identical (the same DOP853 steps: the
    engine no longer caps them at the sample, it samples by dense output); the
    same code on the same numbers gives the same bits, so nothing less is accepted."""
    import numpy as np

    import controllers
    from morphval import systems
    from morphval.sim.simulate import simulate

    system = systems.get("cart_pole")
    law = controllers.make(None, system, "full")
    q0 = np.array(system.closed_loop_state)
    ours = simulate(system, engine="analytic", controller=law, q0=q0, duration=10.0)
    theirs = bench._scipy_rollout(system, law, q0, 10.0)
    np.testing.assert_array_equal(ours.q[-1], theirs.y[:2, -1])
