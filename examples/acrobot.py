"""Acrobot (a two-link arm actuated at the elbow); morphs to a free cart-pole
driven by a torque between cart and pole.

Load it with ``morphval.systems.load_file("examples/acrobot.py")`` (or the
command line's ``--system-file``); it defines two systems, ``acrobot`` and its
target ``cart_pole_torque``, written the way the thesis writes the pendubot
(chapter 5), whose coordinates, groups and row scalings it keeps.

The acrobot
-----------
The pendubot's arm (``planar_arm``, section 5.1, Figure 5.1): q1 is link 1's
angle counterclockwise from the downward vertical, q2 link 2's angle
counterclockwise relative to link 1, so M, C and G are eqs 5.1.13-5.1.15.
Only the elbow is driven: a torque u between link 1 and link 2, positive
counterclockwise on link 2. Its virtual work is u dq2 (q2 is the relative
angle: the reaction -u on link 1 is already in it), so the input map is

    B = [[0], [1]]                                               (cf. eq 5.1.16).

Dimensionless form (Table 5.1, section 5.1.2-5.1.3): the pendubot's coordinates
rho = -(q1 - pi) L1/L2 and q2, time t/gamma with gamma = sqrt(L2/g), groups
k1 = m1/m2, k2 = L2/L1, k8 = I1/(m2 L1^2), k9 = Lc1/L1, the first row divided
by -m2 L1 L2 and the second by m2 L2^2 (and both multiplied by gamma^2).
M_n, C_n q' and G_n are the pendubot's eqs 5.1.29-5.1.31 unchanged; the
input column becomes gamma^2 [0, u/(m2 L2^2)]. With

    tau_N = -gamma^2 u / (m2 L2^2)

(signed, like the pendubot's tau_N in Table 5.1, so that tau_N is the torque
in the direction of theta = -q2, which turns clockwise) the dimensionless
input map is B_n = [[0], [-1]]: |tau_N| is O(1) for u of the order of
m2 g L2, the pendulum's own gravity torque.

The elbow torque is absent from the rho (cart) row at every L1, not only in
the limit: B_n[0] = 0 exactly, because q2 is relative. (In absolute link
angles the reaction -u on link 1 would enter the rho row as -k2 tau_N, which
vanishes like L2/L1: the shoulder pivot, and in the limit the cart's rail,
takes the reaction torque.) The cart is moved only through the inertial
coupling cos(theta) theta''.

The morph (as section 5.1.4)
----------------------------
As L1 grows with (rho, q2) held, k2 -> 0 and, under the growth families of
``planar_arm``, k1 k9^2 + k8 -> k1 (``tip``: L1 - Lc1 and I1 held, k9 -> 1,
k8 -> 0) or k1/3 (``uniform_rod``: Lc1 = L1/2, I1 = m1 L1^2/12). Put
q2 = -theta and multiply the bottom row by -1 (target_signs = (1, -1)):

    [[1 + k1, cos th], [cos th, 1]] [rho'', th'']
        + [[0, -sin(th) th'], [0, 0]] [rho', th'] + [0, -sin th] = [0, tau_N]

with k1 the family's limit mass ratio: eqs 5.1.37-5.1.39 (5.1.38 as corrected,
see the pendubot's erratum) with eq 5.1.40 replaced by tau = [0, tau_N]. This
is the dimensionless inverted-pendulum cart of section 4.1 (eqs 4.1.11-4.1.13)
with an unactuated, free cart and a torque tau on the pendulum about its
hinge, tau_N = gamma^2 tau/(m_p l^2), m_c/m_p = k1 (tip) or k1/3 (uniform
rod), l = L2, m_p = m2: ``AcrobotTarget`` below. Written out,

    (1 + k1) rho'' + cos(th) th'' - sin(th) th'^2 = 0,
    cos(th) rho'' + th'' - sin(th) = tau_N.

Order of convergence: the differences from the limit are, in M_n,
2 k2 cos(q2) + k2^2 + (k1 k9^2 + k8 - lim) (= -2 k1 delta k2 + O(k2^2) for tip,
exactly 2 k2 cos(q2) + k2^2 for the uniform rod) and -k2 off the diagonal; in
C_n q', -k2 sin(q2) q2' rho' and similar; in G_n, k2 sin(q2) - (1 + k9 k1) k2 rho
+ O(k2^2); B_n has none. So at a generic state the accelerations differ from
the target's by O(k2) = O(L2/L1): order 1 in L1 for both families, the
pendubot's order (``convergence_order`` derives it with sympy).
"""
from __future__ import annotations

from morphval.systems import mjcf_util as mu
from morphval.systems.cart_pole import CartPole, CartPoleParams
from morphval.systems.pendubot import Pendubot


# --------------------------------------------------------------------------
class AcrobotTarget(CartPole):
    """Inverted pendulum cart with a free cart and a torque on the pendulum.

    The cart-pole of section 4.1 (``cart_pole``: parameters m_c, m_p, l, g,
    coordinates (x, theta), theta from upright and clockwise, the bob at
    (x + l sin(theta), l cos(theta))), with the cart force removed and a torque
    tau between cart and pendulum, positive in the direction of theta. The cart
    slides without turning, so the reaction torque on it is taken by the rail
    and does no work: tau's virtual work is tau dtheta, B = [[0], [1]].
    M, C, G are eqs 4.1.5-4.1.7 (4.1.11-4.1.13 dimensionless), with
    tau_N = gamma^2 tau/(m_p l^2) (the second row's divisor, as Table 6.1
    carries to the cart in ``cart_pole_fa``).
    """

    name = "cart_pole_torque"
    title = "inverted pendulum cart driven by a pendulum torque"
    section = "7.1"
    Params = CartPoleParams
    inputs = ("tau",)
    default_controller = None
    closed_loop_state = ()

    @staticmethod
    def lagrangian(p):
        """The cart-pole's T and V (eqs 4.1.1-4.1.2); the torque does virtual work on theta."""
        return CartPole.lagrangian(p, B=((0,), (1,)))

    @staticmethod
    def input_matrix(p, xp):
        """Eq 4.1.8 with the input moved to theta: B = [0, 1]^T."""
        return [[0], [1]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 4.1.11's input column for the torque: tau_N enters the pendulum row."""
        return [[0], [1]]

    @staticmethod
    def scaling_terms(p, xp):
        """As the cart-pole's (rho = x/l, rows divided by m_p l and m_p l^2), with
        tau_N = gamma^2 tau/(m_p l^2)."""
        terms = CartPole.scaling_terms(p, xp)
        terms["s_u"] = [p.l / p.g / (p.m_p * p.l ** 2)]
        return terms

    def add_motors(self, root, x, theta):
        """The torque acts on the pendulum hinge; the cart slide is free."""
        mu.motor(root, "tau", theta)


# --------------------------------------------------------------------------
class Acrobot(Pendubot):
    """The acrobot: the pendubot's arm, parameters and equations (M, C, G in every
    form, eqs 5.1.13-5.1.15, 5.1.29-5.1.31, 5.1.37-5.1.39) with the elbow torque u
    as its only input. The planar arm's growth families apply, and the order is
    1 for both (module docstring; sympy's ``convergence_order`` agrees)."""

    name = "acrobot"
    title = "acrobot"
    section = "7.2"
    target = AcrobotTarget
    #: the elbow torque acts on q2 alone (q2 is relative: its reaction is in it)
    actuated = ((0,), (1,))
    default_controller = None
    closed_loop_state = ()

    @staticmethod
    def input_matrix(p, xp):
        """As pendubot eq 5.1.16 with B = [0, 1]^T: the elbow torque."""
        return [[0], [1]]

    @staticmethod
    def scaling_terms(p, xp):
        """rho = -(q1 - pi) L1/L2; rows divided by -L1 m2 L2 and m2 L2^2 (Table 5.1);
        tau_N = -gamma^2 u/(m2 L2^2), the second row's divisor, signed for theta = -q2."""
        terms = Pendubot.scaling_terms(p, xp)
        terms["s_u"] = [-p.L2 / p.g / (p.m2 * p.L2 ** 2)]
        return terms

    @staticmethod
    def input_matrix_n(k, xp):
        """As pendubot eq 5.1.32 with B = [0, -1]^T: no input in the rho row, exactly."""
        return [[0], [-1]]

    @staticmethod
    def input_matrix_m(k, xp):
        """As pendubot eq 5.1.40 with B = [0, 1]^T: tau_N acts on theta alone."""
        return [[0], [1]]

    def mjcf(self, variant="joint"):
        """The pendubot's arm (shoulder at the origin, link 1 hanging down at q1 = 0)
        with the motor on q2 only."""
        self.check_variant(variant)
        root = mu.new_model(f"{self.name}_{variant}", self.params.g)
        _, q2 = self.build_arm(root)
        mu.motor(root, "u", q2)
        return root
